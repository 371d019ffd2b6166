"""Campaign coverage: for every component and fault mode, how many faults were executed,
detected, isolated correctly and tolerated (docs/sweeps.md, "Coverage").

Rows are components: each joint's sensor (encoder) and actuator, each joint's mechanics
(the ``component`` faults on a joint: friction, frictionloss, locked) and the tool's
payload. Columns are fault modes, the fault types of the fault menu
(:data:`anat_mj.faults.spec.MENU`); ``bias`` and ``stuck`` are one column for sensors and
actuators, their meaning given by the row. A cell is ``n/a`` when the mode is not in the
component's menu, ``NOT EXECUTED`` when it is but no ok run injected it, else counts.

Counts are over the injected faults of runs with status ``ok``, one per (run, fault),
as in the summary (:func:`anat_mj.sweeps.summary.fault_records`):

- executed: faults of that component and mode;
- detected: ``fault<i>.detected``;
- isolated: ``fault<i>.isolation_correct`` (isolated as the right target and joint);
- tolerated: the faulty joint's ``tracking_rmse_post_fault`` (every joint's for a
  payload) is at most :data:`TOLERANCE_FACTOR` times the fault-free run's RMSE over the
  same window. The fault-free run is a row of the same sweep with no fault and the same
  value on every swept axis that is not a ``faults`` key path (seed, base, observer...).
  Rows carry the fault-free run's RMSE only as ``tracking_rmse`` (from
  ``output.settling_time`` to the end), so a fault is judged only where that is the
  post-fault window, which the faulty row itself shows: its ``tracking_rmse`` equals its
  ``tracking_rmse_post_fault`` (settling time = onset). Faults that cannot be judged
  (no fault-free run, another window) are counted as unjudged, never as tolerated or not.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from anat_mj.faults.spec import MENU
from anat_mj.sweeps.summary import fault_ids, fault_records, natural_order

__all__ = [
    "NA",
    "NOT_EXECUTED",
    "TOLERANCE_FACTOR",
    "Cell",
    "applies",
    "component_key",
    "component_label",
    "components",
    "coverage",
    "format_coverage",
    "joints_of",
    "modes",
]

#: Tolerated: post-fault tracking RMSE at most this many times the fault-free run's.
TOLERANCE_FACTOR = 2.0
NA = "n/a"
NOT_EXECUTED = "NOT EXECUTED"
#: The component key of a payload (it sits at the ``tool`` site and has no joint).
TOOL = "tool"
#: Unjudged reasons, as counted in a cell.
NO_REFERENCE = "no fault-free run"
OTHER_WINDOW = "settling_time != onset"

_PER_JOINT = re.compile(r"^(?:tracking_rmse|control_effort|chattering)\.(.+)$")


@dataclass
class Cell:
    """The counts of one (component, mode) cell.

    Attributes:
        executed: Injected faults in ok runs.
        detected: Of those, detected.
        isolated: Of those, isolated correctly.
        tolerated: Of the judged ones, tolerated.
        judged: Faults whose tolerance could be judged.
        unjudged: Faults not judged, by reason (:data:`NO_REFERENCE`, :data:`OTHER_WINDOW`).
        runs: The run ids, in row order.
    """

    executed: int = 0
    detected: int = 0
    isolated: int = 0
    tolerated: int = 0
    judged: int = 0
    unjudged: dict[str, int] = field(default_factory=dict)
    runs: list[str] = field(default_factory=list)


def joints_of(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The robot's joints, from the per-joint metric columns (``tracking_rmse.<joint>``...)
    and the faults' joints, in natural order (q2 before q10)."""
    joints = {m.group(1) for r in rows for k in r if (m := _PER_JOINT.match(k))}
    for fid in fault_ids(rows):
        joints |= {
            str(r[f"{fid}.joint"])
            for r in rows
            if r.get(f"{fid}.joint") is not None and r.get(f"{fid}.type") != "payload"
        }
    return sorted(joints, key=natural_order)


def component_key(target: Any, joint: Any, fault_type: Any) -> str:
    """``target/joint``; a payload is ``component/tool`` whatever its (ignored) joint."""
    return f"component/{TOOL}" if fault_type == "payload" else f"{target}/{joint}"


def components(joints: Sequence[str]) -> list[str]:
    """Every component key: sensors, actuators, mechanics per joint, then the payload."""
    keys = [f"{target}/{j}" for target in ("sensor", "actuator", "component") for j in joints]
    return [*keys, f"component/{TOOL}"]


def component_label(key: str) -> str:
    """``sensor q3``, ``actuator q3``, ``mechanics q3``, ``payload (tool)``."""
    target, joint = key.split("/", 1)
    if target == "component":
        return "payload (tool)" if joint == TOOL else f"mechanics {joint}"
    return f"{target} {joint}"


def modes(extra: Sequence[str] = ()) -> list[str]:
    """The fault types of the menu, each once, in menu order, then ``extra`` types seen
    in the rows that the menu lacks (a plugin's)."""
    names = list(dict.fromkeys(t for menu in MENU.values() for t in menu))
    return names + [t for t in dict.fromkeys(extra) if t not in names]


def applies(key: str, mode: str) -> bool:
    """Whether ``mode`` is in the menu of the component ``key``'s target (a payload
    only at the tool, the other component faults only on a joint)."""
    target, joint = key.split("/", 1)
    if target == "component" and (mode == "payload") != (joint == TOOL):
        return False
    return mode in MENU.get(target, {})


def _is_fault_free(row: dict[str, Any], ids: Sequence[str]) -> bool:
    return row.get("status") == "ok" and all(row.get(f"{fid}.id") is None for fid in ids)


def _match_key(row: dict[str, Any], axes: Sequence[str]) -> str:
    """The values of the non-fault axes: equal for a faulty run and its fault-free one."""
    return json.dumps([row.get(a) for a in axes], sort_keys=True, default=str)


def _tolerance(
    row: dict[str, Any], fid: str, ref: dict[str, Any] | None, joints: Sequence[str]
) -> bool | str:
    """True/False (tolerated or not), or the reason it cannot be judged."""
    if ref is None:
        return NO_REFERENCE
    joint = row.get(f"{fid}.joint")
    judged = joints if row.get(f"{fid}.type") == "payload" or joint is None else [joint]
    within = []
    for j in judged:
        post = row.get(f"tracking_rmse_post_fault.{j}")
        whole = row.get(f"tracking_rmse.{j}")
        free = ref.get(f"tracking_rmse.{j}")
        if post is None or free is None or whole != post:  # another window than t >= onset
            return OTHER_WINDOW
        within.append(post <= TOLERANCE_FACTOR * free)
    return all(within) if within else OTHER_WINDOW


def coverage(rows: Sequence[dict[str, Any]], axes: Sequence[str] = ("seed",)) -> dict[str, Any]:
    """The coverage block of report.json (module docstring for the definitions).

    Args:
        rows: The sweep's rows (results.parquet).
        axes: The swept axes (``sweep.json`` ``axes``); a fault-free run matches a
            faulty one on those that are not ``faults`` key paths.

    Returns:
        ``{"components", "labels", "modes", "cells", "not_executed", "tolerance",
        "runs_not_ok"}``; ``cells[component][mode]`` is ``{"state": "n/a"}``,
        ``{"state": "NOT EXECUTED"}`` or ``{"state": "executed", executed, detected,
        isolated, tolerated, judged, unjudged, runs}``.
    """
    ids = fault_ids(rows)
    keys = [a for a in axes if not a.startswith("faults")]
    refs: dict[str, dict[str, Any]] = {}
    for r in rows:
        if _is_fault_free(r, ids):
            refs.setdefault(_match_key(r, keys), r)
    joints = joints_of(rows)
    cells: dict[tuple[str, str], Cell] = {}
    for x in fault_records(rows):
        row, fid = x["row"], x["fault"]
        fault_type = str(row.get(f"{fid}.type"))
        key = component_key(row.get(f"{fid}.target"), row.get(f"{fid}.joint"), fault_type)
        cell = cells.setdefault((key, fault_type), Cell())
        cell.executed += 1
        cell.detected += x["detected"]
        cell.isolated += x["correct"]
        cell.runs.append(str(row.get("run_id")))
        verdict = _tolerance(row, fid, refs.get(_match_key(row, keys)), joints)
        if isinstance(verdict, bool):
            cell.judged += 1
            cell.tolerated += verdict
        else:
            cell.unjudged[verdict] = cell.unjudged.get(verdict, 0) + 1
    names = components(joints)
    names += sorted({k for k, _ in cells} - set(names), key=natural_order)
    columns = modes([m for _, m in cells])
    table: dict[str, dict[str, dict[str, Any]]] = {}
    missing = []
    for key in names:
        table[key] = {}
        for mode in columns:
            cell = cells.get((key, mode))
            if cell is not None:
                table[key][mode] = {"state": "executed", **cell.__dict__}
            elif applies(key, mode):
                table[key][mode] = {"state": NOT_EXECUTED}
                missing.append([key, mode])
            else:
                table[key][mode] = {"state": NA}
    return {
        "components": names,
        "labels": {k: component_label(k) for k in names},
        "modes": columns,
        "cells": table,
        "not_executed": missing,
        "tolerance": {
            "factor": TOLERANCE_FACTOR,
            "criterion": (
                f"post-fault tracking RMSE of the faulty joint (every joint for a payload) "
                f"<= {TOLERANCE_FACTOR:g} x the fault-free run's tracking RMSE over the same "
                "window (t >= onset)"
            ),
            "reference": (
                "the sweep's fault-free ok run with equal values of the axes "
                f"{keys}; its tracking_rmse (from output.settling_time) is the post-fault "
                "window only where the faulty row's tracking_rmse equals its "
                "tracking_rmse_post_fault, elsewhere the fault is unjudged"
            ),
            "fault_free_runs": len(refs),
        },
        "runs_not_ok": sum(r.get("status") != "ok" for r in rows),
    }


def cell_text(cell: dict[str, Any]) -> str:
    """``executed / detected / isolated / tolerated``; tolerated is ``–`` when no fault
    was judged and ``t of j`` when only j of them were."""
    if cell["state"] != "executed":
        return str(cell["state"])
    if cell["judged"] == 0:
        tolerated = "–"
    elif cell["judged"] < cell["executed"]:
        tolerated = f"{cell['tolerated']} of {cell['judged']}"
    else:
        tolerated = str(cell["tolerated"])
    return f"{cell['executed']} / {cell['detected']} / {cell['isolated']} / {tolerated}"


def format_coverage(block: dict[str, Any]) -> str:
    """The coverage matrix as markdown, its legend, and the NOT EXECUTED cells listed."""
    modes_ = block["modes"]
    lines = ["| component | " + " | ".join(modes_) + " |", "|" + "---|" * (len(modes_) + 1)]
    for key in block["components"]:
        cells = [cell_text(block["cells"][key][m]) for m in modes_]
        lines.append(f"| {block['labels'][key]} | " + " | ".join(cells) + " |")
    tol = block["tolerance"]
    unjudged: dict[str, int] = {}
    for row in block["cells"].values():
        for cell in row.values():
            for reason, n in cell.get("unjudged", {}).items():
                unjudged[reason] = unjudged.get(reason, 0) + n
    lines += [
        "",
        "Each cell: executed / detected / isolated correctly / tolerated, counts of "
        f"injected faults in ok runs. Tolerated: {tol['criterion']}; reference: "
        f"{tol['reference']} (fault-free runs: {tol['fault_free_runs']}). "
        "`–`: no fault of the cell could be judged; `t of j`: only j could. "
        "n/a: the mode is not in the component's fault menu.",
        "",
    ]
    if unjudged:
        lines += ["Unjudged faults: " + ", ".join(f"{n} ({r})" for r, n in unjudged.items())]
        lines += [""]
    if block["runs_not_ok"]:
        lines += [f"{block['runs_not_ok']} runs not ok are not counted.", ""]
    missing = block["not_executed"]
    lines.append(f"{NOT_EXECUTED} ({len(missing)} of the applicable cells):")
    lines += [f"- {block['labels'][k]}: {m}" for k, m in missing] or ["- none"]
    return "\n".join(lines)
