"""``anat-mj report SWEEP_DIR``: report.md with the summary tables and PNG plots.

Plots (matplotlib, Agg backend, written only when the data has them):

- ``detection_vs_magnitude.png``: detection rate and mean detection delay against
  the fault magnitude, one line per observer and fault type;
- ``confusion.png``: the isolation confusion matrix;
- ``roc.png``: when a swept key path contains ``threshold``: threshold against false
  alarm rate, and detection rate against false alarm rate (ROC), per observer.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.sweep.results import read_manifest, read_results
from anat_mj.sweep.spec import SweepError
from anat_mj.sweep.summary import (
    confusion_matrix,
    fault_records,
    format_confusion,
    format_table,
    group_table,
    signature_tables,
)


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError:
        raise SweepError("anat-mj report needs matplotlib: pip install matplotlib") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, path: Path, grid: Sequence[Any] = ()) -> None:
    """Light grid on ``grid``'s axes, tight layout, PNG at 120 dpi; the figure is closed."""
    for ax in grid:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def magnitude_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Detection rate and delay per (observer, fault type, magnitude)."""
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = defaultdict(list)
    for x in fault_records(rows):
        fault_type = x["row"].get(f"{x['fault']}.type")
        cells[(x["row"].get("observer"), fault_type, x["magnitude"])].append(x)
    table = []
    for (observer, fault_type, magnitude), xs in sorted(cells.items(), key=lambda kv: str(kv[0])):
        delays = [x["delay"] for x in xs if x["detected"] and x["delay"] is not None]
        table.append({
            "observer": observer, "fault_type": fault_type, "magnitude": magnitude,
            "faults": len(xs), "detection_rate": float(np.mean([x["detected"] for x in xs])),
            "delay_mean": float(np.mean(delays)) if delays else None,
        })  # fmt: skip
    return table


def _plot_magnitude(table: list[dict[str, Any]], path: Path) -> bool:
    series: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in table:
        if isinstance(r["magnitude"], int | float):
            series[f"{r['observer'] or 'no observer'} · {r['fault_type']}"].append(r)
    if not series:
        return False
    plt = _pyplot()
    fig, (ax_rate, ax_delay) = plt.subplots(1, 2, figsize=(11, 4))
    for label, rs in sorted(series.items()):
        rs = sorted(rs, key=lambda r: r["magnitude"])
        m = [r["magnitude"] for r in rs]
        ax_rate.plot(m, [r["detection_rate"] for r in rs], "o-", label=label)
        delay = [np.nan if r["delay_mean"] is None else r["delay_mean"] for r in rs]
        ax_delay.plot(m, delay, "o-", label=label)
    ax_rate.set(xlabel="fault magnitude", ylabel="detection rate", ylim=(-0.05, 1.05))
    ax_delay.set(xlabel="fault magnitude", ylabel="mean detection delay [s]")
    ax_rate.legend(fontsize="small")
    _save(plt, fig, path, grid=(ax_rate, ax_delay))
    return True


def _plot_confusion(rows: Sequence[dict[str, Any]], path: Path) -> bool:
    true, isolated, counts = confusion_matrix(rows)
    if not true:
        return False
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(1.2 + 0.8 * len(isolated), 1.2 + 0.6 * len(true)))
    ax.imshow(counts, cmap="Blues")
    ax.set_xticks(range(len(isolated)), isolated, rotation=45, ha="right")
    ax.set_yticks(range(len(true)), true)
    ax.set(xlabel="isolated as", ylabel="true fault")
    for (i, j), n in np.ndenumerate(counts):
        ax.text(
            j,
            i,
            str(n),
            ha="center",
            va="center",
            color="white" if n > counts.max() / 2 else "black",
        )
    _save(plt, fig, path)
    return True


def _plot_roc(rows: Sequence[dict[str, Any]], axes: Sequence[str], path: Path) -> bool:
    keys = [a for a in axes if "threshold" in a]
    if not keys:
        return False
    key = keys[0]
    by_obs: dict[Any, list[dict[str, Any]]] = defaultdict(list)
    for r in group_table(rows, ["observer", key]):
        if isinstance(r[key], int | float) and r["false_alarm_rate"] is not None:
            by_obs[r["observer"]].append(r)
    if not by_obs:
        return False
    plt = _pyplot()
    fig, (ax_thr, ax_roc) = plt.subplots(1, 2, figsize=(11, 4))
    for observer, rs in sorted(by_obs.items(), key=lambda kv: str(kv[0])):
        rs = sorted(rs, key=lambda r: r[key])
        far = [r["false_alarm_rate"] for r in rs]
        ax_thr.plot([r[key] for r in rs], far, "o-", label=str(observer))
        tdr = [np.nan if r["detection_rate"] is None else r["detection_rate"] for r in rs]
        ax_roc.plot(far, tdr, "o-", label=str(observer))
    ax_thr.set(xlabel=key, ylabel="false alarm rate")
    values = [r[key] for rs in by_obs.values() for r in rs]
    if min(values) > 0 and max(values) >= 10 * min(values):
        ax_thr.set_xscale("log")  # thresholds swept over decades
    ax_roc.set(xlabel="false alarm rate", ylabel="detection rate", ylim=(-0.05, 1.05))
    ax_thr.legend(fontsize="small")
    _save(plt, fig, path, grid=(ax_thr, ax_roc))
    return True


def write_report(
    sweep_dir: Path, out: Path | None = None, group_by: list[str] | None = None
) -> Path:
    """Write ``report.md`` and its PNGs; return the markdown file's path.

    Raises:
        SweepError: ``sweep_dir`` holds no results.
    """
    if not sweep_dir.is_dir():
        raise SweepError(f"{sweep_dir}: not a sweep directory")
    rows = read_results(sweep_dir)
    if not rows:
        raise SweepError(f"{sweep_dir}: no results.parquet or results.jsonl rows")
    manifest = read_manifest(sweep_dir)
    out = out or sweep_dir / "report"
    out.mkdir(parents=True, exist_ok=True)
    by = group_by or manifest.get("group_by") or []
    statuses: dict[str, int] = defaultdict(int)
    for r in rows:
        statuses[str(r.get("status"))] += 1
    md = [f"# Sweep {manifest.get('name', sweep_dir.name)}", "",
          f"{len(rows)} runs: " + ", ".join(f"{n} {s}" for s, n in sorted(statuses.items())),
          "", f"## Summary by {', '.join(by) or '(all runs)'}", "",
          format_table(group_table(rows, by), markdown=True), "",
          "## Detection against fault magnitude", "",
          format_table(magnitude_table(rows), markdown=True), ""]  # fmt: skip
    if _plot_magnitude(magnitude_table(rows), out / "detection_vs_magnitude.png"):
        md += ["![detection against magnitude](detection_vs_magnitude.png)", ""]
    md += ["## Isolation confusion matrix", "", format_confusion(rows, markdown=True), ""]
    if _plot_confusion(rows, out / "confusion.png"):
        md += ["![confusion matrix](confusion.png)", ""]
    tables = signature_tables(rows)
    if tables:
        md += ["## Measured fault signature tables", "",
               "Share of runs in which each residual fired while the fault was on "
               "(one run per fault: the signature matrix).", ""]  # fmt: skip
        for family, table in tables.items():
            md += [f"### {family}", "", format_table(table, markdown=True), ""]
    if _plot_roc(rows, manifest.get("axes", []), out / "roc.png"):
        md += ["## Thresholds and false alarms (ROC)", "", "![ROC](roc.png)", ""]
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:
        md += ["## Failed runs", "", format_table(
            [{"run_id": r["run_id"], "status": r["status"], "error": r.get("error")}
             for r in failed[:100]], markdown=True), ""]  # fmt: skip
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path
