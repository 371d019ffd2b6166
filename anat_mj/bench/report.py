"""Writing a scorecard: JSON (the figures), markdown (the same as tables) and plots."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.bench.ftc_report import cell
from anat_mj.bench.method import Method, calibration_file
from anat_mj.bench.suite import Suite

__all__ = ["render_markdown", "write_scorecard"]


def _ordered(suite: Suite, rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rows in the suite's case order, then by seed: the order runs finished in (which
    the worker count sets) changes no sum."""
    index = {c.id: i for i, c in enumerate(suite.cases)}

    def key(r: dict[str, Any]) -> tuple[int, str, int]:
        case, _, variant = str(r.get("name")).partition("#")
        return index.get(case, len(index)), variant, int(r.get("seed", 0))

    return sorted(rows, key=key)


def write_scorecard(
    out: Path,
    suite: Suite,
    method: Method,
    split: str,
    rows: Sequence[dict[str, Any]],
    fault_free: Sequence[dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """scorecard.json, scorecard.md and the plots in ``out``; the scorecard mapping.
    ``fault_free``: an FTC suite's fault-free twins."""
    from anat_mj.bench.fdi_card import fdi_scorecard
    from anat_mj.bench.ftc import ftc_scorecard
    from anat_mj.bench.ftc_report import ftc_markdown, ftc_plots
    from anat_mj.sweeps.results import write_text_atomic

    rows = _ordered(suite, rows)
    card: dict[str, Any] = {
        "suite": suite.label,
        "content_hash": suite.content_hash,
        "split": split,
        "method": method.name,
        "kind": method.kind,
        "method_keys": method.overrides,
    }
    calibration = calibration_file(out, suite, method)
    if calibration.is_file():
        seeds = json.loads(calibration.read_text())["provenance"]["seeds"]
        card["calibration"] = {"split": "train", "seeds": len(seeds), "first": min(seeds),
                               "last": max(seeds)}  # fmt: skip
    if fault_free is not None:
        card.update(ftc_scorecard(suite, rows, _ordered(suite, fault_free)))
        text = ftc_markdown(card)
    else:
        card.update(fdi_scorecard(suite, rows))
        text = render_markdown(card)
    write_text_atomic(out / "scorecard.json", json.dumps(card, indent=2, default=str) + "\n")
    write_text_atomic(out / "scorecard.md", text)
    if fault_free is not None:
        ftc_plots(out, card)
    else:
        _plots(out, suite, rows, card)
    return card


def render_markdown(card: dict[str, Any]) -> str:
    """The scorecard as markdown tables (docs/benchmark.md explains each)."""
    fa = card["false_alarms"]
    lines = [
        f"# {card['method']} on {card['suite']} ({card['split']} split)",
        "",
        f"{card['runs']} runs ({card['faulty_runs']} faulty, {card['fault_free_runs']} "
        f"fault-free; {card['not_ok']} not ok). Suite content hash `{card['content_hash'][:12]}`.",
        "",
        "## False alarms",
        "",
        "| over | false alarms | fault-free hours | per hour |",
        "| --- | --- | --- | --- |",
    ]
    for key, label in (
        ("all_runs", "every run's fault-free time"),
        ("fault_free_runs", "fault-free runs"),
    ):
        f = fa[key]
        lines.append(f"| {label} | {f['false_alarms']} | {cell(f['fault_free_hours'])} | "
                     f"{cell(f['per_hour'])} |")  # fmt: skip
    lines += ["", "## Detection per class and magnitude (multiple of the floor)", ""]
    lines += ["| class | bin | runs | detection rate | delay median [s] | delay p95 [s] |",
              "| --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    for cls, bins in card["detection"].items():
        for bin_, d in bins.items():
            lines.append(f"| {cls} | {bin_} | {d['runs']} | {cell(d['detection_rate'])} | "
                         f"{cell(d['delay_median'])} | {cell(d['delay_p95'])} |")  # fmt: skip
    tf = card["threshold_free"]
    lines += [
        "",
        f"## Threshold-free ({tf['unit']}; {tf['negatives']} fault-free runs as negatives)",
        "",
        "| class | runs | AUROC | AUPRC |",
        "| --- | --- | --- | --- |",
    ]
    for cls, a in tf["per_class"].items():
        lines.append(f"| {cls} | {a['runs']} | {cell(a['auroc'])} | {cell(a['auprc'])} |")
    lines.append(f"| all | {tf['all']['runs']} | {cell(tf['all']['auroc'])} | "
                 f"{cell(tf['all']['auprc'])} |")  # fmt: skip
    lines += ["", f"Score: {tf['score']}."]
    md = card["min_detectable"]
    lines += ["", f"## Minimum detectable fault ({md['rule']})", ""]
    if not md["false_alarm_rule_met"]:
        lines += ["The false-alarm rule is not met: no minimum is credited.", ""]
    joints = sorted({j for per in md["per_class"].values() for j in per})
    lines += ["| class | " + " | ".join(joints) + " |", "| --- |" + " --- |" * len(joints)]
    for cls, per in md["per_class"].items():
        lines.append(f"| {cls} | " + " | ".join(cell(per.get(j)) for j in joints) + " |")
    iso = card["isolation"]
    lines += ["", "## Isolation", "",
              f"Accuracy {cell(iso['accuracy'])} of faulty runs, "
              f"{cell(iso['accuracy_of_detected'])} of detected ones. Confusion (true down, "
              "isolated across):", ""]  # fmt: skip
    cols = sorted({c for row in iso["confusion"].values() for c in row})
    lines += ["| true | " + " | ".join(cols) + " |", "| --- |" + " --- |" * len(cols)]
    for true, row in iso["confusion"].items():
        lines.append(f"| {true} | " + " | ".join(str(row.get(c, 0)) for c in cols) + " |")
    return "\n".join(lines) + "\n"


def _plots(out: Path, suite: Suite, rows: list[dict[str, Any]], card: dict[str, Any]) -> None:
    """detection.png (rate against the multiple of the floor, per class) and roc.png
    (per-run ROC per target, against the fault-free runs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for cls, bins in card["detection"].items():
        pts = sorted((float(b[1:]), d["detection_rate"]) for b, d in bins.items() if b != "-")
        if pts:
            ax.plot(*zip(*pts, strict=True), marker="o", label=cls)
    ax.set(xscale="log", xlabel="magnitude [floors]", ylabel="detection rate", ylim=(-0.02, 1.02))
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(out / "detection.png", dpi=110)
    plt.close(fig)
    cases = {c.id: c for c in suite.cases}
    ok = [r for r in rows if r.get("status") == "ok"]
    neg = np.array([r.get("fault_free_peak_score") or 0.0 for r in ok
                    if cases[r["name"]].target is None])  # fmt: skip
    fig, ax = plt.subplots(figsize=(5, 5))
    for target in ("sensor", "actuator", "component"):
        pos = np.array([r.get("fault0.detection_score") or 0.0 for r in ok
                        if cases[r["name"]].target == target])  # fmt: skip
        if pos.size and neg.size:
            levels = np.unique(np.concatenate([pos, neg, [np.inf]]))[::-1]
            fpr = [(neg >= x).mean() for x in levels]
            tpr = [(pos >= x).mean() for x in levels]
            ax.plot(fpr, tpr, label=target)
    ax.plot([0, 1], [0, 1], color="grey", lw=0.5)
    ax.set(xlabel="false positive rate (fault-free runs)", ylabel="true positive rate")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "roc.png", dpi=110)
    plt.close(fig)
