"""A matplotlib quick look at one run (``RunResult.plot()``, ``anat-mj plot RUN_DIR``).

One row per joint: on the left the true position q against the reference q_ref and
the position feedback q̂ the controller used [m or rad]; on the right that joint's
residuals against their thresholds. Each fault's active window is shaded on its
joint's row (and on every row for a payload). Headless: the Agg backend.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["quick_look"]


def _residuals_of(joint: str, columns: Mapping[str, np.ndarray]) -> list[str]:
    """Residual names that end with this joint's number (``….q3``, ``….tau3``)."""
    number = joint.removeprefix("q")
    names = [k.removeprefix("residual.") for k in columns if k.startswith("residual.")]
    return [r for r in names if r.rsplit(".", 1)[-1] in (f"q{number}", f"tau{number}")]


def _shade_faults(ax: Any, t: np.ndarray, columns: Mapping, faults: list, joint: str) -> None:
    for fault in faults:
        if fault.get("joint") not in (joint, None):
            continue
        beta = np.asarray(columns.get(f"fault.{fault['id']}", np.zeros_like(t)))
        on = beta > 0
        if on.any():
            ax.fill_between(
                t, 0, 1, where=on, transform=ax.get_xaxis_transform(), color="tab:red",
                alpha=0.12, linewidth=0, label=f"fault {fault['id']}",
            )  # fmt: skip


def quick_look(
    columns: Mapping[str, np.ndarray], summary: Mapping[str, Any], path: str | Path | None = None
) -> Any:
    """Draw the quick look; save it as PNG at ``path`` (150 dpi) when given.

    Args:
        columns: The run's timeseries columns.
        summary: The run's summary mapping (joints, faults).
        path: Optional PNG file to write.

    Returns:
        The matplotlib Figure.
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    t = np.asarray(columns["t"])
    joints = list(summary["joints"])
    faults = list(summary.get("faults") or [])
    fig, axes = plt.subplots(
        len(joints), 2, figsize=(11, 1.9 * len(joints) + 0.8), sharex=True, squeeze=False
    )
    for row, joint in enumerate(joints):
        left, right = axes[row]
        unit = (summary.get("joint_units") or {}).get(joint, "m or rad")
        left.plot(t, columns[f"qref.{joint}"], color="0.5", lw=1.0, ls="--", label="q_ref")
        left.plot(t, columns[f"q.{joint}"], color="tab:blue", lw=1.0, label="q (true)")
        left.plot(
            t, columns[f"qhat.{joint}"], color="tab:orange", lw=1.2, ls=":", label="q̂ (feedback)"
        )
        left.set_ylabel(f"{joint} [{unit}]")
        _shade_faults(left, t, columns, faults, joint)
        residuals = _residuals_of(joint, columns)
        for name in residuals:
            (line,) = right.plot(t, columns[f"residual.{name}"], lw=0.8, label=name)
            right.plot(t, columns[f"threshold.{name}"], color=line.get_color(), lw=0.8, ls=":")
        right.set_ylabel("residual")
        if right.lines:  # residuals span decades (a fault's spike against the noise)
            right.set_yscale("log")
            floor = min(float(np.min(columns[f"threshold.{n}"])) for n in residuals)
            right.set_ylim(bottom=max(floor * 1e-2, 1e-12))
        _shade_faults(right, t, columns, faults, joint)
        if row == 0:
            left.set_title("position [m or rad]", fontsize=9)
            right.set_title("residuals named for this joint (log scale)", fontsize=9)
            left.legend(loc="upper right", fontsize=7, ncol=3)
        if right.lines:
            right.legend(loc="upper right", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(
        f"{summary.get('scenario', 'run')} (seed {summary.get('seed', '?')}): positions "
        "and residuals (dotted: thresholds; shaded: faults)",
        fontsize=10,
    )
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=150)
    return fig
