"""The tolerance check of one run: the same scenario and seed with no response, and
with no fault, beside the run itself (docs/fault-tolerance.md).

Every fault-tolerant response is judged against these two baselines: a response that
leaves the faulty joint's post-fault tracking worse than ``response: none`` is a bug,
and the fault-free run is what a perfect response would give.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from anat_mj.config.scenario import Scenario

__all__ = ["tolerance_block", "tolerance_lines"]


def tolerance_block(scenario: Scenario, summary: dict[str, Any], seed: int) -> dict[str, Any]:
    """Post-fault tracking RMSE of each faulty joint [m or rad]: with the response,
    with ``response: none``, and in the fault-free run, on the same seed.

    Returns:
        ``{joint: {"response": …, "none": …, "fault_free": …}}``, plus ``"onset"``,
        the first onset [s] from which the post-fault RMSE is taken in all three.
    """
    from anat_mj.loop.runner import run_scenario

    joints = sorted({f["joint"] for f in summary["faults"] if f.get("joint")})
    # copies with top-level keys replaced (already validated parts)
    supervisor = scenario.supervisor.model_copy(update={"response": "none"})
    none = scenario.model_copy(update={"supervisor": supervisor})
    free = scenario.model_copy(update={"faults": []})
    onset = min(f["onset"] for f in summary["faults"])
    free_run = run_scenario(free, seed=seed)
    none_summary = run_scenario(none, seed=seed).summary
    free_post = _post_fault(free_run, onset)
    post = summary.get("tracking_rmse_post_fault") or {}
    none_post = none_summary.get("tracking_rmse_post_fault") or {}
    block: dict[str, Any] = {"onset": onset}
    for joint in joints:
        block[joint] = {
            "response": post.get(joint),
            "none": none_post.get(joint),
            "fault_free": free_post.get(joint),
        }
    if summary.get("task") is not None:  # a tool_path run: the tool's error too [m]
        block["tool"] = {
            "response": summary["task"]["tool_rmse_post_fault"],
            "none": none_summary["task"]["tool_rmse_post_fault"],
            "fault_free": free_post["tool"],
        }
    return block


def _post_fault(result: Any, onset: float) -> dict[str, float]:
    """The fault-free run's tracking RMSE from ``onset`` on, per joint [m or rad], and in
    a ``tool_path`` run the tool's [m], as ``"tool"``."""
    c = result.columns
    keep = np.asarray(c["t"]) >= onset
    post = {
        j: float(np.sqrt(np.mean((c[f"qref.{j}"][keep] - c[f"q.{j}"][keep]) ** 2)))
        for j in result.summary["joints"]
    }
    if "tool.x" in c:
        error = np.stack([c[f"tool.{a}"][keep] - c[f"tool_ref.{a}"][keep] for a in "xyz"], axis=1)
        post["tool"] = float(np.sqrt(np.mean(np.sum(error**2, axis=1))))
    return post


def tolerance_lines(block: dict[str, Any]) -> list[str]:
    """The CLI's lines for a tolerance block."""
    lines = [
        f"post-fault tracking RMSE from {block['onset']:.4g} s [m or rad; tool: m]:",
        f"  {'joint':<8}{'response':>12}{'none':>12}{'fault-free':>12}",
    ]
    for joint, row in block.items():
        if joint == "onset":
            continue
        cells = "".join(
            f"{'-' if v is None else format(v, '.4g'):>12}"
            for v in (row["response"], row["none"], row["fault_free"])
        )
        lines.append(f"  {joint:<8}{cells}")
    return lines
