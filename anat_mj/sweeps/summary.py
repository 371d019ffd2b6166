"""Grouped figures of a sweep's results, and the isolation confusion matrix.

Per group of rows (equal values of the ``group_by`` columns), over runs with status
``ok`` (failed runs are counted, never scored):

- ``detection_rate``: detected faults / injected faults;
- ``delay_mean``, ``delay_p95``: of the detection delay of detected faults [s];
- ``false_alarm_rate``: mean of the runs' sample-based false alarm rate (share of
  fault-free ticks in alarm); ``false_alarm_runs``: share of runs with at least one
  false alarm;
- ``isolation_accuracy``: correctly isolated faults / injected faults (a fault never
  isolated counts as wrong).
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from anat_mj.sweeps.spec import SweepError

__all__ = [
    "as_list",
    "check_group_by",
    "confusion_matrix",
    "fault_ids",
    "fault_records",
    "format_confusion",
    "format_table",
    "group_table",
    "natural_order",
    "signature_tables",
]

_FAULT_COLUMN = re.compile(r"^fault\d+\.")
_DETECTED = re.compile(r"^(fault\d+)\.detected$")


def fault_ids(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The faults (``fault<i>``, by position in the scenario) that have metric columns
    in any row."""
    ids = {m.group(1) for r in rows for k in r if (m := _DETECTED.match(k))}
    return sorted(ids, key=lambda name: int(name.removeprefix("fault")))


def fault_records(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One record per (ok run, injected fault): truth, detection and isolation."""
    ids = fault_ids(rows)
    out = []
    for row in rows:
        if row.get("status") != "ok":
            continue
        for fid in ids:
            detected = row.get(f"{fid}.detected")
            if detected is None:
                continue
            f = f"{fid}."
            target = row.get(f"{f}isolated_as.target")
            out.append({
                "row": row, "fault": fid, "detected": bool(detected),
                "delay": row.get(f"{f}detection_delay"),
                "correct": bool(row.get(f"{f}isolation_correct")),
                "true": f"{row.get(f + 'target')}/{row.get(f + 'joint')}",
                "isolated": "none" if target is None
                else f"{target}/{row.get(f + 'isolated_as.joint')}",
                "magnitude": row.get(f"{f}magnitude"),
            })  # fmt: skip
    return out


def _key(value: Any) -> Any:
    return json.dumps(value, sort_keys=True) if isinstance(value, list | dict) else value


def check_group_by(rows: Sequence[dict[str, Any]], by: Sequence[str]) -> None:
    """Raise SweepError for a grouping column that no row has."""
    columns = {k for r in rows for k in r}
    for key in by:
        if rows and key not in columns:
            raise SweepError(
                f"--group-by: unknown column {key!r}; swept and descriptive columns are "
                f"{sorted(c for c in columns if not _FAULT_COLUMN.match(c))}"
            )


def _mean(values: list[float]) -> float | None:
    return float(np.mean(values)) if values else None


def _figures(rows: list[dict[str, Any]], records: list[dict[str, Any]]) -> dict[str, Any]:
    ok = [r for r in rows if r.get("status") == "ok"]
    delays = [x["delay"] for x in records if x["detected"] and x["delay"] is not None]
    far = [r["false_alarm_rate"] for r in ok if r.get("false_alarm_rate") is not None]
    n = len(records)
    return {
        "runs": len(rows),
        "failed": len(rows) - len(ok),
        "faults": n,
        "detection_rate": sum(x["detected"] for x in records) / n if n else None,
        "delay_mean": _mean(delays),
        "delay_p95": float(np.percentile(delays, 95)) if delays else None,
        "false_alarm_rate": _mean(far),
        "false_alarm_runs": _mean([float((r.get("false_alarms") or 0) > 0) for r in ok]),
        "isolation_accuracy": sum(x["correct"] for x in records) / n if n else None,
    }


def group_table(rows: Sequence[dict[str, Any]], by: Sequence[str]) -> list[dict[str, Any]]:
    """The summary figures per group, groups in order of first appearance."""
    check_group_by(rows, by)
    groups: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(_key(row.get(k)) for k in by), []).append(row)
    records = fault_records(rows)
    table = []
    for key, members in groups.items():
        ids = {id(r) for r in members}
        mine = [x for x in records if id(x["row"]) in ids]
        table.append({**dict(zip(by, key, strict=True)), **_figures(members, mine)})
    return table


def confusion_matrix(rows: Sequence[dict[str, Any]]) -> tuple[list[str], list[str], np.ndarray]:
    """Counts of true fault ``target/joint`` (rows) against ``isolated_as`` (columns,
    ``none`` for never isolated)."""
    records = fault_records(rows)
    true = sorted({x["true"] for x in records})
    isolated = sorted({x["isolated"] for x in records} - {"none"})
    isolated += ["none"] if any(x["isolated"] == "none" for x in records) else []
    counts = np.zeros((len(true), len(isolated)), int)
    for x in records:
        counts[true.index(x["true"]), isolated.index(x["isolated"])] += 1
    return true, isolated, counts


def _cell(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def format_table(records: Sequence[dict[str, Any]], markdown: bool = False) -> str:
    """Records (equal keys) as an aligned text table, or a markdown table."""
    if not records:
        return "(no rows)"
    names = list(records[0])
    cells = [[_cell(r.get(n)) for n in names] for r in records]
    if markdown:
        lines = ["| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
        return "\n".join([*lines, *("| " + " | ".join(c) + " |" for c in cells)])
    widths = [max(len(n), *(len(c[i]) for c in cells)) for i, n in enumerate(names)]
    lines = ["  ".join(n.ljust(w) for n, w in zip(names, widths, strict=True))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)) for row in cells]
    return "\n".join(lines)


def format_confusion(rows: Sequence[dict[str, Any]], markdown: bool = False) -> str:
    """The confusion matrix as a table (true fault down, isolated as across)."""
    true, isolated, counts = confusion_matrix(rows)
    if not true:
        return "(no faults injected)"
    records = [
        {"true \\ isolated as": t, **{c: int(counts[i, j]) for j, c in enumerate(isolated)}}
        for i, t in enumerate(true)
    ]
    return format_table(records, markdown)


def _tuning(observer: Any) -> str:
    """`` (filter_tau=0.5)`` from the row's observer label ``stw_uio(filter_tau=0.5)``."""
    if isinstance(observer, str) and observer.endswith(")") and "(" in observer:
        return " (" + observer.split("(", 1)[1]
    return ""


def signature_tables(rows: Sequence[dict[str, Any]]) -> dict[str, list[dict[str, Any]]]:
    """Measured fault signature tables, one per residual family (observer and scheme)
    and observer tuning (``stw_uio.dos (filter_tau=0.5)``).

    Each table has a row per true fault ``target/joint`` and a column per residual of
    the family: the share of (ok) runs with that fault in which the residual fired
    while the fault was on (``fault<i>.residuals_fired``). With one run per fault
    the entries are 0 or 1 and the table is the thesis's signature matrix.
    """
    fired_by: dict[tuple[str, str], dict[str, list[int]]] = {}
    for x in fault_records(rows):
        names = as_list(x["row"].get("residuals"))
        fired = set(as_list(x["row"].get(f"{x['fault']}.residuals_fired")))
        tuning = _tuning(x["row"].get("observer"))
        for r in names:  # its family: its bank, stw_tosmo.gos for stw_tosmo.gos.q3
            cell = fired_by.setdefault((r.rsplit(".", 1)[0] + tuning, x["true"]), {})
            cell.setdefault(r, []).append(int(r in fired))
    out: dict[str, list[dict[str, Any]]] = {}
    for (fam, true), cell in sorted(
        fired_by.items(), key=lambda kv: (kv[0][0], natural_order(kv[0][1]))
    ):
        ordered = sorted(cell.items(), key=lambda kv: natural_order(kv[0]))
        row = {"fault \\ residual": true}
        row.update((r.rsplit(".", 1)[1], float(np.mean(v))) for r, v in ordered)
        out.setdefault(fam, []).append(row)
    return out


def as_list(value: Any) -> list[Any]:
    """A list column as stored: a list, or its JSON text (results.parquet)."""
    if value is None:
        return []
    return json.loads(value) if isinstance(value, str) else list(value)


def natural_order(name: str) -> tuple[str, int]:
    """Sort key of names ending in a number: q2 before q10 (after the last dot)."""
    digits = "".join(c for c in name.rsplit(".", 1)[-1] if c.isdigit())
    return (name.rstrip("0123456789"), int(digits) if digits else -1)
