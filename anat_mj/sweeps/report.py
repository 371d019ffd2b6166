"""``anat-mj report SWEEP_DIR``: report.md with the summary tables and PNG plots.

Plots (matplotlib, Agg backend, :data:`DPI` dpi, written only when the data has them;
docs/sweeps.md describes them):

- ``detection_vs_magnitude.png``: per fault target, type and magnitude unit, the
  detection rate (Wilson 95 % interval, detected/n at each point) and the mean
  detection delay of the detected runs (Student t 95 % interval, n at each point)
  against the magnitude, one line per observer; above the delay panel, the undetected
  runs out of n at every magnitude, so that no run is dropped from the figure;
- ``confusion.png``: the isolation confusion matrix, row-normalised (each true fault's
  share of runs per isolation), with the counts in each cell;
- ``roc.png``: when a swept key path contains ``threshold``: threshold against false
  alarm rate, and detection rate against false alarm rate (ROC), per observer, both
  with 95 % intervals;
- ``coverage.png``: the campaign coverage matrix (:mod:`anat_mj.sweeps.coverage`),
  component down, fault mode across, each executed cell coloured by its share of
  faults isolated correctly and labelled executed / detected / isolated / tolerated.

``report.json`` holds the figures behind the report: its ``coverage`` block
(:func:`anat_mj.sweeps.coverage.coverage`).
"""

from __future__ import annotations

import json
import math
import os
import re
from collections import Counter, defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.sweeps.coverage import (
    NA,
    NOT_EXECUTED,
    cell_text,
    coverage,
    format_coverage,
)
from anat_mj.sweeps.intervals import t_interval, wilson_interval
from anat_mj.sweeps.results import read_manifest, read_results, write_text_atomic
from anat_mj.sweeps.spec import SweepError
from anat_mj.sweeps.summary import (
    as_list,
    confusion_matrix,
    fault_records,
    format_confusion,
    format_table,
    group_table,
    signature_tables,
)

__all__ = [
    "confusion_fractions",
    "joint_unit",
    "magnitude_table",
    "magnitude_unit",
    "residual_unit",
    "roc_table",
    "threshold_unit",
    "write_report",
]

#: Resolution of every PNG [dots per inch].
DPI = 200
#: Confidence level of every interval in the plots and the magnitude table.
CONFIDENCE = 0.95


def _pyplot() -> Any:
    try:
        import matplotlib
    except ImportError:
        raise SweepError("anat-mj report needs matplotlib: pip install matplotlib") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, path: Path, grid: Sequence[Any] = ()) -> None:
    """Light grid on ``grid``'s axes, PNG at :data:`DPI` through a temporary sibling
    renamed over ``path`` (a reader never sees half a file); the figure is closed.
    Figures are made with the constrained layout, which keeps titles, labels and the
    legend inside the canvas."""
    for ax in grid:
        ax.grid(alpha=0.3)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        fig.savefig(tmp, dpi=DPI, format="png")
        os.replace(tmp, path)
    finally:
        plt.close(fig)
        tmp.unlink(missing_ok=True)


# -- units ---------------------------------------------------------------------------

#: (unit on a slide joint, the lift q1; unit on a hinge) per physical quantity.
_JOINT_UNITS = {
    "position": ("m", "rad"),
    "force": ("N", "N·m"),
    "damping": ("N·s/m", "N·m·s/rad"),
}
#: The unit of each fault type's magnitude (docs/faults.md, "Fault menu"): a key of
#: :data:`_JOINT_UNITS` (depends on the joint) or the unit itself; ``–`` dimensionless.
_MAGNITUDE_UNITS = {
    ("sensor", "bias"): "position",
    ("sensor", "constant"): "position",
    ("sensor", "noise"): "position",
    ("sensor", "scale"): "–",
    ("sensor", "delay"): "s",
    ("actuator", "loss_of_effectiveness"): "–",
    ("actuator", "bias"): "force",
    ("actuator", "saturation"): "force",
    ("component", "payload"): "kg",
    ("component", "friction"): "damping",
    ("component", "frictionloss"): "force",
}


def joint_unit(quantity: str, joint: Any, position_unit: Any = None) -> str:
    """``quantity``'s unit on ``joint``. ``position_unit`` is the joint's own (the
    results' ``fault<i>.joint_unit``: ``m`` on a slide, ``rad`` on a hinge). Without
    it, every joint but q1 is a hinge, and q1, the lift on robots that have one and a
    hinge otherwise, gets both (``m or rad``)."""
    slide, hinge = _JOINT_UNITS[quantity]
    if position_unit in ("m", "rad"):
        return slide if position_unit == "m" else hinge
    return f"{slide} or {hinge}" if joint == "q1" else hinge


def magnitude_unit(target: Any, fault_type: Any, joint: Any, position_unit: Any = None) -> str:
    """The unit of a fault's magnitude (``unused`` for types that ignore it)."""
    unit = _MAGNITUDE_UNITS.get((target, fault_type))
    if unit is None:
        return "unused"
    return joint_unit(unit, joint, position_unit) if unit in _JOINT_UNITS else unit


def residual_unit(name: str) -> str | None:
    """A residual's unit from its name: ``….q3`` an output (position) residual,
    ``….tau3`` a generalised-momentum (force) one; ``None`` when the name says neither."""
    m = re.fullmatch(r"(q|tau)(\d+)", name.rsplit(".", 1)[-1])
    if m is None:
        return None
    return joint_unit("position" if m[1] == "q" else "force", f"q{m[2]}")


def threshold_unit(residuals: Sequence[str]) -> str:
    """The unit of one threshold applied to every residual in ``residuals``."""
    units = {residual_unit(r) for r in residuals}
    if not units or None in units:
        return "residual's unit"
    if len(units) == 1:
        return str(units.pop())
    hinge = [u for u in units if u is not None and " or " not in u]
    both = [u for u in units if u is not None and " or " in u]
    if len(hinge) == 1 and all(u.endswith(f" or {hinge[0]}") for u in both):
        slides = sorted(u.split(" or ")[0] for u in both)
        return f"{hinge[0]}; {', '.join(slides)} on a lift q1"
    return " or ".join(sorted(str(u) for u in units))


# -- tables --------------------------------------------------------------------------


def _order(value: Any) -> tuple[int, Any]:
    """Numbers by value, then anything else by its text."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return (0, value)
    return (1, str(value))


def magnitude_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Detection per (observer, fault target, type, magnitude unit, magnitude), pooled
    over every other column: the injected faults, how many were (un)detected, the
    detection rate with its Wilson interval, and the mean delay of the detected ones
    with its t interval (``None`` with fewer than two detected)."""
    cells: dict[tuple[Any, ...], list[dict[str, Any]]] = defaultdict(list)
    for x in fault_records(rows):
        row, fid = x["row"], x["fault"]
        target, fault_type = row.get(f"{fid}.target"), row.get(f"{fid}.type")
        unit = magnitude_unit(
            target, fault_type, row.get(f"{fid}.joint"), row.get(f"{fid}.joint_unit")
        )
        cells[(row.get("observer"), target, fault_type, unit, x["magnitude"])].append(x)
    table = []
    for key, xs in sorted(
        cells.items(), key=lambda kv: (tuple(str(v) for v in kv[0][:4]), _order(kv[0][4]))
    ):
        observer, target, fault_type, unit, magnitude = key
        detected = sum(x["detected"] for x in xs)
        delays = [x["delay"] for x in xs if x["detected"] and x["delay"] is not None]
        rate_ci = wilson_interval(detected, len(xs), CONFIDENCE)
        delay_ci = t_interval(delays, CONFIDENCE) or (None, None)
        joints = sorted({str(x["row"].get(f"{x['fault']}.joint")) for x in xs} - {"None"})
        table.append({
            "observer": observer, "target": target, "fault_type": fault_type,
            "joints": ",".join(joints), "magnitude": magnitude, "unit": unit,
            "faults": len(xs), "detected": detected,
            "undetected": len(xs) - detected, "detection_rate": detected / len(xs),
            "rate_ci_low": rate_ci[0], "rate_ci_high": rate_ci[1],
            "delay_mean": float(np.mean(delays)) if delays else None,
            "delay_ci_low": delay_ci[0], "delay_ci_high": delay_ci[1],
        })  # fmt: skip
    return table


def confusion_fractions(counts: np.ndarray) -> np.ndarray:
    """Row-normalised confusion matrix: each true fault's row divided by its number of
    faults (a row of zeros stays zeros)."""
    totals = counts.sum(axis=1, keepdims=True)
    return np.divide(counts, totals, out=np.zeros(counts.shape), where=totals > 0)


def roc_table(rows: Sequence[dict[str, Any]], key: str) -> list[dict[str, Any]]:
    """Per (observer, value of the threshold column ``key``), over ok runs: runs, the
    mean per-run false alarm rate with its t interval (clipped to [0, 1]), faults,
    detected faults and the detection rate with its Wilson interval (``None`` without
    faults)."""
    records: dict[int, list[dict[str, Any]]] = defaultdict(list)
    for x in fault_records(rows):
        records[id(x["row"])].append(x)
    groups: dict[tuple[Any, Any], list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        if r.get("status") == "ok" and isinstance(r.get(key), int | float):
            groups[(r.get("observer"), r[key])].append(r)
    table = []
    for (observer, threshold), members in sorted(
        groups.items(), key=lambda kv: (str(kv[0][0]), kv[0][1])
    ):
        far = [
            float(r["false_alarm_rate"]) for r in members if r.get("false_alarm_rate") is not None
        ]
        faults = [x for r in members for x in records[id(r)]]
        detected = sum(x["detected"] for x in faults)
        far_ci = t_interval(far, CONFIDENCE)
        rate_ci = wilson_interval(detected, len(faults), CONFIDENCE) if faults else (None, None)
        table.append({
            "observer": observer, key: threshold, "runs": len(members),
            "false_alarm_rate": float(np.mean(far)) if far else None,
            "far_ci_low": max(0.0, far_ci[0]) if far_ci else None,
            "far_ci_high": min(1.0, far_ci[1]) if far_ci else None,
            "faults": len(faults), "detected": detected,
            "detection_rate": detected / len(faults) if faults else None,
            "rate_ci_low": rate_ci[0], "rate_ci_high": rate_ci[1],
        })  # fmt: skip
    return table


# -- plots ---------------------------------------------------------------------------

_MARKERS = "osD^v<>ph*"
_RATE_CI = "detection rate: 95 % Wilson score interval over the injected faults"


def _series_name(observer: Any) -> str:
    return "no observer" if observer is None else str(observer)


def _style(names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """errorbar's line, marker and cap keywords per series: a colour and a marker fixed
    across a figure's panels."""
    caps = {"capsize": 3, "ms": 5, "lw": 1.2}
    return {
        n: {"fmt": f"{_MARKERS[i % len(_MARKERS)]}-", "color": f"C{i % 10}", **caps}
        for i, n in enumerate(names)
    }


def _legend(fig: Any, style: dict[str, dict[str, Any]], labels: dict[str, str]) -> None:
    from matplotlib.lines import Line2D

    handles = [
        Line2D([], [], color=s["color"], marker=s["fmt"][0], label=labels.get(n, n))
        for n, s in style.items()
    ]
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=min(len(handles), 4),
        fontsize="small",
        title="observer",
        title_fontsize="small",
    )


def _scale(values: Sequence[float]) -> str:
    """``log`` for positive values over a decade or more, ``symlog`` for such values with
    a zero among them, else ``linear``."""
    positive = [v for v in values if v > 0]
    if len(positive) < 2 or max(positive) < 10 * min(positive) or min(values) < 0:
        return "linear"
    return "log" if len(positive) == len(values) else "symlog"


def _dodge(
    xs: Sequence[float], j: int, count: int, span: Sequence[float], scale: str
) -> list[float]:
    """Shift series ``j`` of ``count`` a little sideways so that equal x values of several
    series do not hide one another's error bars."""
    if count == 1:
        return list(xs)
    offset = j - (count - 1) / 2
    if scale != "linear":
        positive = [v for v in span if v > 0]
        factor = 10 ** (0.012 * offset * math.log10(max(positive) / min(positive)))
        return [x * factor for x in xs]
    width = (max(span) - min(span)) or abs(max(span)) or 1.0
    return [x + 0.012 * offset * width for x in xs]


def _set_x(ax: Any, values: Sequence[float], scale: str) -> None:
    """x scale, a tick at every swept value, and a margin that keeps the end points (and
    their labels) off the frame, a single value included."""
    lo, hi = min(values), max(values)
    if scale == "linear":
        pad = 0.1 * ((hi - lo) or abs(hi) or 1.0)
        ax.set_xlim(lo - pad, hi + pad)
    else:
        positive = [v for v in values if v > 0]
        factor = 10 ** (0.08 * math.log10(max(positive) / min(positive)))
        if scale == "symlog":
            ax.set_xscale("symlog", linthresh=min(positive))
            ax.set_xlim(-0.3 * min(positive), hi * factor)
        else:
            ax.set_xscale("log")
            ax.set_xlim(lo / factor, hi * factor)
    ax.set_xticks(values, [f"{v:g}" for v in values], rotation=45 if len(values) > 5 else 0)
    ax.minorticks_off()


def _bars(
    rs: Sequence[dict[str, Any]], mean: str, low: str, high: str, scale: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """errorbar's values, the records' ``mean`` key, and its ``yerr`` rows (below, above)
    from their ``low`` and ``high`` keys, both times ``scale``; NaN where there is no
    value or interval."""
    m, lo, hi = (
        np.array([np.nan if r[k] is None else r[k] for r in rs], float) for k in (mean, low, high)
    )
    return scale * m, scale * np.clip(np.vstack([m - lo, hi - m]), 0.0, None)  # 1e-17 below


def _count_strip(
    ax: Any,
    series: dict[str, list[dict[str, Any]]],
    xs: dict[str, list[float]],
    names: Sequence[str],
    style: dict[str, dict[str, Any]],
    key: str,
    label: str,
) -> None:
    """A row of ``key``/n texts per series above a panel, at the panel's x positions;
    nonzero counts in bold."""
    for name, rs in series.items():
        colour = style[name]["color"]
        for x, r in zip(xs[name], rs, strict=True):
            ax.text(
                x,
                names.index(name),
                f"{r[key]}/{r['faults']}",
                ha="center",
                va="center",
                fontsize=7.5,
                color=colour,
                fontweight="bold" if r[key] else "normal",
            )
    ax.set(ylim=(len(names) - 0.4, -0.6), yticks=[])
    ax.set_ylabel(label, rotation=0, ha="right", va="center", fontsize=8)
    ax.tick_params(labelbottom=False, bottom=False)


def _plot_magnitude(table: list[dict[str, Any]], path: Path, title: str = "") -> bool:
    kinds: dict[tuple[Any, Any, str], dict[str, list[dict[str, Any]]]] = defaultdict(
        lambda: defaultdict(list)
    )
    for r in table:
        if isinstance(r["magnitude"], int | float) and not isinstance(r["magnitude"], bool):
            kinds[(r["target"], r["fault_type"], r["unit"])][_series_name(r["observer"])].append(r)
    if not kinds:
        return False
    plt = _pyplot()
    names = sorted({n for series in kinds.values() for n in series})
    style = _style(names)
    ratios = [0.45 + 0.28 * len(names), 3.2] * len(kinds)
    fig = plt.figure(figsize=(11, 1.9 + sum(ratios)), layout="constrained")
    grid = fig.add_gridspec(2 * len(kinds), 2, height_ratios=ratios)
    axes = []
    for i, ((target, fault_type, unit), series) in enumerate(sorted(kinds.items(), key=str)):
        strips = [fig.add_subplot(grid[2 * i, c]) for c in (0, 1)]
        ax_rate = fig.add_subplot(grid[2 * i + 1, 0], sharex=strips[0])
        ax_delay = fig.add_subplot(grid[2 * i + 1, 1], sharex=strips[1])
        axes += [ax_rate, ax_delay]
        magnitudes = sorted({r["magnitude"] for rs in series.values() for r in rs})
        joints = sorted(
            {j for rs in series.values() for r in rs for j in r["joints"].split(",") if j}
        )
        scale = _scale(magnitudes)
        mine = [n for n in names if n in series]
        series = {n: sorted(series[n], key=lambda r: r["magnitude"]) for n in mine}
        xs = {
            n: _dodge([r["magnitude"] for r in rs], j, len(mine), magnitudes, scale)
            for j, (n, rs) in enumerate(series.items())
        }
        for name, rs in series.items():
            rate, rate_err = _bars(rs, "detection_rate", "rate_ci_low", "rate_ci_high", 100)
            ax_rate.errorbar(xs[name], rate, yerr=rate_err, **style[name])
            delay, delay_err = _bars(rs, "delay_mean", "delay_ci_low", "delay_ci_high")
            ax_delay.errorbar(xs[name], delay, yerr=delay_err, **style[name])
        _count_strip(strips[0], series, xs, names, style, "detected", "detected\n/ n")
        _count_strip(strips[1], series, xs, names, style, "undetected", "not detected\n/ n")
        on = f" on {', '.join(joints)}" if joints else ""
        strips[0].set_title(f"Detection rate, {target} {fault_type}{on}")
        strips[1].set_title(f"Detection delay, {target} {fault_type}{on}")
        label = f"{target} {fault_type} magnitude [{unit}]"
        for ax in (ax_rate, ax_delay):
            _set_x(ax, magnitudes, scale)
        ax_rate.set(
            xlabel=label,
            ylabel="detection rate\n[% of injected faults]",
            ylim=(-5, 105),
            yticks=range(0, 101, 20),
        )
        ax_delay.set(xlabel=label, ylabel="detection delay [s]\n(mean over detected runs)")
        tops = [r["delay_ci_high"] or r["delay_mean"] for rs in series.values() for r in rs]
        if any(tops):
            ax_delay.set_ylim(0, 1.15 * max(t for t in tops if t is not None))
        else:
            ax_delay.text(
                0.5,
                0.5,
                "no fault detected",
                transform=ax_delay.transAxes,
                ha="center",
                va="center",
                color="0.4",
            )
    _legend(fig, style, {})
    fig.suptitle(
        f"{title + ': ' if title else ''}detection against fault magnitude, per observer "
        f"(pooled over the other swept axes; n = injected faults per point)\n{_RATE_CI}; "
        "delay: 95 % Student t interval over the detected runs",
        fontsize=10,
    )
    _save(plt, fig, path, grid=axes)
    return True


def _plot_confusion(rows: Sequence[dict[str, Any]], path: Path, title: str = "") -> bool:
    true, isolated, counts = confusion_matrix(rows)
    if not true:
        return False
    fractions = confusion_fractions(counts)
    totals = counts.sum(axis=1)
    plt = _pyplot()
    fig, ax = plt.subplots(
        figsize=(max(5.5, 3.2 + 1.0 * len(isolated)), max(4.2, 2.2 + 0.75 * len(true))),
        layout="constrained",
    )
    image = ax.imshow(fractions, cmap="Blues", vmin=0.0, vmax=1.0, aspect="auto")
    ax.set_xticks(
        range(len(isolated)),
        isolated,
        rotation=45 if len(isolated) > 3 else 0,
        ha="right" if len(isolated) > 3 else "center",
    )
    ax.set_yticks(range(len(true)), [f"{t} (n={n})" for t, n in zip(true, totals, strict=True)])
    ax.set(
        xlabel="isolated as (target/joint; none: never isolated)",
        ylabel="true fault (target/joint)",
    )
    for (i, j), share in np.ndenumerate(fractions):
        label = f"{share:.2f}\n{counts[i, j]}/{totals[i]}"
        colour = "white" if share > 0.5 else "black"
        ax.text(j, i, label, ha="center", va="center", fontsize=9, color=colour)
    fig.colorbar(image, ax=ax, label="share of the true fault's runs [0–1]", shrink=0.9)
    ax.set_title(
        f"{title + ': ' if title else ''}isolation confusion matrix\n"
        f"row-normalised, {int(counts.sum())} injected faults in ok runs",
        fontsize=10,
    )
    _save(plt, fig, path)
    return True


def _plot_roc(
    rows: Sequence[dict[str, Any]], axes: Sequence[str], path: Path, title: str = ""
) -> bool:
    key = next((a for a in axes if "threshold" in a), None)
    if key is None:
        return False
    by_obs: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in roc_table(rows, key):
        if r["false_alarm_rate"] is not None:
            by_obs[_series_name(r["observer"])].append(r)
    if not by_obs:
        return False
    residuals = sorted(
        {n for r in rows if r.get("status") == "ok" for n in as_list(r.get("residuals"))}
    )
    unit = threshold_unit(residuals)
    plt = _pyplot()
    style = _style(sorted(by_obs))
    fig, (ax_thr, ax_roc) = plt.subplots(1, 2, figsize=(11, 5), layout="constrained")
    labels = {}
    thresholds = sorted({r[key] for rs in by_obs.values() for r in rs})
    scale = _scale(thresholds)
    for name, rs in by_obs.items():
        look = style[name]
        far, far_err = _bars(rs, "false_alarm_rate", "far_ci_low", "far_ci_high", 100)
        ax_thr.errorbar([r[key] for r in rs], far, yerr=far_err, **look)
        tdr, tdr_err = _bars(rs, "detection_rate", "rate_ci_low", "rate_ci_high", 100)
        ax_roc.errorbar(far, tdr, xerr=far_err, yerr=tdr_err, alpha=0.9, **look)
        sizes = {(r["runs"], r["faults"]) for r in rs}
        if len(sizes) == 1:
            runs, faults = sizes.pop()
            labels[name] = f"{name} (n = {runs} runs, {faults} faults per point)"
        else:
            for r, y in zip(rs, far, strict=True):
                ax_thr.annotate(
                    f"n={r['runs']}",
                    (r[key], y),
                    xytext=(0, 4),
                    textcoords="offset points",
                    ha="center",
                    fontsize=7,
                    color=look["color"],
                )
    _set_x(ax_thr, thresholds, scale)
    ax_thr.set(
        xlabel=f"detector threshold ({key}) [{unit}]",
        ylabel="false alarm rate [% of fault-free ticks]",
        title="False alarms against the threshold",
    )
    ax_roc.set(
        xlabel="false alarm rate [% of fault-free ticks]",
        ylabel="detection rate [% of injected faults]",
        ylim=(-5, 105),
        title="ROC: detection against false alarms",
    )
    highs = [r["far_ci_high"] or r["false_alarm_rate"] for rs in by_obs.values() for r in rs]
    worst = 100 * max(highs)
    if worst >= 10:  # most points near 0 %, a few far out: linear up to 1 %, log beyond
        ax_roc.set_xscale("symlog", linthresh=1.0, linscale=0.6)
        ticks = [v for v in (0, 0.5, 1, 2, 5, 10, 20, 50, 100) if v <= 1.5 * worst]
        ax_roc.set_xticks(ticks, [f"{v:g}" for v in ticks])
        ax_roc.minorticks_off()
        ax_roc.set_xlim(-0.2, 1.3 * worst)
    _legend(fig, style, labels)
    fig.suptitle(
        f"{title + ': ' if title else ''}thresholds and false alarms, one point per "
        f"observer and threshold\n{_RATE_CI}; false alarm rate: 95 % Student t interval "
        "of the mean over runs",
        fontsize=10,
    )
    _save(plt, fig, path, grid=(ax_thr, ax_roc))
    return True


def _plot_coverage(block: dict[str, Any], path: Path, title: str = "") -> bool:
    """The coverage matrix: executed cells coloured by the share of their faults isolated
    correctly (0-1), NOT EXECUTED cells red, n/a cells grey."""
    names, modes = block["components"], block["modes"]
    if not any(c["state"] == "executed" for row in block["cells"].values() for c in row.values()):
        return False
    plt = _pyplot()
    share = np.full((len(names), len(modes)), np.nan)
    fig, ax = plt.subplots(
        figsize=(2.6 + 0.8 * len(modes), 1.8 + 0.36 * len(names)), layout="constrained"
    )
    for i, key in enumerate(names):
        for j, mode in enumerate(modes):
            cell = block["cells"][key][mode]
            if cell["state"] == "executed":
                share[i, j] = cell["isolated"] / cell["executed"]
                colour = "white" if share[i, j] > 0.5 else "black"
                text = cell_text(cell).replace(" / ", "/")
            elif cell["state"] == NOT_EXECUTED:
                ax.add_patch(_rectangle(j, i, "#d62728"))
                text, colour = "NOT\nEXECUTED", "white"
            else:
                ax.add_patch(_rectangle(j, i, "0.88"))
                text, colour = NA, "0.45"
            ax.text(j, i, text, ha="center", va="center", fontsize=7, color=colour)
    # YlGn: a share of 0 is pale yellow, not the grey of n/a nor the white of the frame
    image = ax.imshow(share, cmap="YlGn", vmin=0.0, vmax=1.0, aspect="auto")
    ax.set_xticks(range(len(modes)), modes, rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(len(names)), [block["labels"][k] for k in names], fontsize=8)
    ax.set(xlabel="fault mode (fault type)", ylabel="component")
    fig.colorbar(image, ax=ax, label="share of executed faults isolated correctly [0–1]")
    missing = len(block["not_executed"])
    ax.set_title(
        f"{title + ': ' if title else ''}campaign coverage, {missing} applicable cells "
        "NOT EXECUTED\ncell: executed/detected/isolated correctly/tolerated (faults in ok "
        f"runs); tolerated: post-fault RMSE <= {block['tolerance']['factor']:g}x fault-free, "
        "– not judged",
        fontsize=9,
    )
    _save(plt, fig, path)
    return True


def _rectangle(x: int, y: int, colour: str) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle((x - 0.5, y - 0.5), 1.0, 1.0, color=colour, zorder=0)


def write_report(
    sweep_dir: Path, out: Path | None = None, group_by: list[str] | None = None
) -> Path:
    """Write ``report.md``, ``report.json`` (its ``coverage`` block) and the PNGs; return
    the markdown file's path.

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
    statuses = Counter(str(r.get("status")) for r in rows)
    magnitudes = magnitude_table(rows)
    title = str(manifest.get("name", sweep_dir.name))
    md = [f"# Sweep {title}", "",
          f"{len(rows)} runs: " + ", ".join(f"{n} {s}" for s, n in sorted(statuses.items())),
          "", f"## Summary by {', '.join(by) or '(all runs)'}", "",
          format_table(group_table(rows, by), markdown=True), "",
          "## Detection against fault magnitude", "",
          format_table(magnitudes, markdown=True), ""]  # fmt: skip
    if _plot_magnitude(magnitudes, out / "detection_vs_magnitude.png", title):
        md += ["![detection against magnitude](detection_vs_magnitude.png)", "",
               "Detection rate with its 95 % Wilson interval (labels: detected/n), mean "
               "delay of the detected runs with its 95 % t interval (labels: n), and the "
               "undetected runs out of n above the delay panel.", ""]  # fmt: skip
    md += ["## Isolation confusion matrix", "", format_confusion(rows, markdown=True), ""]
    if _plot_confusion(rows, out / "confusion.png", title):
        md += ["![confusion matrix](confusion.png)", "",
               "Row-normalised: each cell is the share of the true fault's runs isolated "
               "as the column, with the count (cell/row total).", ""]  # fmt: skip
    tables = signature_tables(rows)
    if tables:
        md += ["## Measured fault signature tables", "",
               "Share of runs in which each residual fired while the fault was on "
               "(one run per fault: the signature matrix).", ""]  # fmt: skip
        for family, table in tables.items():
            md += [f"### {family}", "", format_table(table, markdown=True), ""]
    if _plot_roc(rows, manifest.get("axes", []), out / "roc.png", title):
        md += ["## Thresholds and false alarms (ROC)", "", "![ROC](roc.png)", ""]
    block = coverage(rows, manifest.get("axes") or ["seed"])
    md += ["## Coverage", "", format_coverage(block), ""]
    if _plot_coverage(block, out / "coverage.png", title):
        md += ["![coverage matrix](coverage.png)", ""]
    failed = [r for r in rows if r.get("status") != "ok"]
    if failed:
        md += ["## Failed runs", "", format_table(
            [{"run_id": r["run_id"], "status": r["status"], "error": r.get("error")}
             for r in failed[:100]], markdown=True), ""]  # fmt: skip
    report = {"sweep": title, "runs": len(rows), "coverage": block}
    write_text_atomic(out / "report.json", json.dumps(report, indent=2, allow_nan=False) + "\n")
    write_text_atomic(out / "report.md", "\n".join(md))
    return out / "report.md"
