"""The FTC scorecard as markdown tables and a plot (anat_mj.bench.ftc)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["cell", "ftc_markdown", "ftc_plots"]


def cell(value: Any, digits: int = 3) -> str:
    """A scorecard table cell: ``–`` for None, floats to ``digits`` significant digits."""
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def ftc_markdown(card: dict[str, Any]) -> str:
    """Per class and joint: recovered share, recovery time, peak deviation, RMSE after
    recovery over fault-free, control effort; method beside ``response: none``."""
    lines = [
        f"# {card['method']} on {card['suite']} ({card['split']} split)",
        "",
        f"{card['runs']} faulty runs (the method's response and `response: none`), "
        f"{card['fault_free_twins']} fault-free twins, {card['not_ok']} not ok. Recovery: "
        f"{card['recovery_rule']}. Suite content hash `{card['content_hash'][:12]}`.",
        "",
        "Each cell: the method / `response: none`. Deviations and RMSE in the joint's "
        "unit (m on q1, rad elsewhere; a payload is judged on q1); times in s.",
        "",
        "| class | joint | runs | recovered | within 0.5 s | recovery time median (max) | "
        "peak deviation median (max) | RMSE after recovery / fault-free, median | "
        "effort median (fault-free) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for cls, joints in card["per_class"].items():
        for joint, f in joints.items():
            m, n = f["method"], f["none"]

            def pair(key: str, stat: str, m: dict = m, n: dict = n) -> str:
                return f"{cell(m[key][stat])} / {cell(n[key][stat])}"

            time = (
                f"{cell(m['recovery_time']['median'])} ({cell(m['recovery_time']['max'])})"
                f" / {cell(n['recovery_time']['median'])}"
            )
            peak = (
                f"{cell(m['peak_deviation']['median'])} ({cell(m['peak_deviation']['max'])})"
                f" / {cell(n['peak_deviation']['median'])}"
            )
            effort = (
                f"{pair('control_effort', 'median')} "
                f"({cell(f['fault_free_control_effort']['median'])})"
            )
            lines.append(
                f"| {cls} | {joint} | {m['runs']} | {cell(m['recovered'])} / "
                f"{cell(n['recovered'])} | {cell(m['within_target'])} / "
                f"{cell(n['within_target'])} | {time} | {peak} | "
                f"{pair('rmse_after_recovery_over_fault_free', 'median')} | {effort} |"
            )
    target = card["abrupt_actuator_target"]
    verdict = "met" if target["met"] else "not met"
    lines += [
        "",
        f"## Abrupt actuator biases (10 % and 20 % of the force limit): recovery within "
        f"{target['target_s']:g} s ({verdict})",
        "",
        "| joint | runs | within | longest recovery [s] | the others (status) |",
        "| --- | --- | --- | --- | --- |",
    ]
    for joint, e in target["per_joint"].items():
        misses = "; ".join(f"{k} ×{v}" for k, v in e["misses"].items()) or "–"
        lines.append(f"| {joint} | {e['runs']} | {e['within']} | {cell(e['longest'])} | {misses} |")
    if target["other_classes"]:
        lines += ["", "The other abrupt actuator faults, every joint:", "",
                  "| class | how the runs ended | why |", "| --- | --- | --- |"]  # fmt: skip
        for cls, block in target["other_classes"].items():
            ended = "; ".join(f"{k} ×{v}" for k, v in block["status"].items())
            lines.append(f"| {cls} | {ended} | {block['why'] or '–'} |")
    controller = (card.get("method_keys") or {}).get("controller") or {}
    if controller.get("compensation") == "always":
        lines += [
            "",
            "This controller compensates f̂ on every joint from t = 0 (`compensation: "
            "always`): that is its law, not a supervisor response, so `response: none` runs "
            "the same law and gives the same figures. Compare it with the plain "
            "controllers' `none` columns instead.",
        ]
    return "\n".join(lines) + "\n"


def ftc_plots(out: Path, card: dict[str, Any]) -> None:
    """recovery.png: per class and joint, the share recovered, method against none."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels, method, none = [], [], []
    for cls, joints in card["per_class"].items():
        for joint, f in joints.items():
            labels.append(f"{cls.split('.', 1)[1]} {joint}")
            method.append(f["method"]["recovered"] or 0.0)
            none.append(f["none"]["recovered"] or 0.0)
    fig, ax = plt.subplots(figsize=(max(6, 0.3 * len(labels)), 4))
    x = range(len(labels))
    ax.bar([i - 0.2 for i in x], method, width=0.4, label=card["method"])
    ax.bar([i + 0.2 for i in x], none, width=0.4, label="response: none")
    ax.set_xticks(list(x), labels, rotation=90, fontsize=6)
    ax.set(ylabel="share recovered", ylim=(0, 1.05))
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "recovery.png", dpi=110)
    plt.close(fig)
