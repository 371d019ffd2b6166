"""A finished world's summary.json mapping and its task-space columns, from what its
loop recorded (anat_mj.loop.lockstep.World)."""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any

import mujoco
import numpy as np

from anat_mj.loop.build import obstacle_names
from anat_mj.record.metrics import run_metrics
from anat_mj.record.scores import run_scores

__all__ = ["run_summary", "task_columns"]


def _joint_units(model: mujoco.MjModel, joints: tuple[str, ...]) -> dict[str, str]:
    """Each joint's position unit: m for a slide (the lift), rad for a hinge."""
    slide = mujoco.mjtJoint.mjJNT_SLIDE
    return {j: "m" if model.joint(j).type[0] == slide else "rad" for j in joints}


def run_summary(
    loop: Any, seed: int, columns: dict[str, np.ndarray], wall: float
) -> dict[str, Any]:
    s = loop.scenario
    cfg = s.robot.configuration()  # the module structure; robot: the name given (anat5)
    sim_time = loop.rows * loop.period
    summary: dict[str, Any] = {
        "scenario": s.name,
        "seed": seed,
        "status": loop.status,
        "diverged_at": loop.diverged_at,
        # only an interrupted run has the key (the summaries of the others stay as they were)
        **({"interrupted_at": loop.interrupted_at} if loop.status == "interrupted" else {}),
        "error": loop.message,
        "sim_time": sim_time,
        "steps": loop.rows,
        "wall_time": wall,
        "realtime_factor": sim_time / wall if wall > 0 else None,
        "robot": s.robot.model or cfg.name,
        "modules": {"name": cfg.name, **asdict(cfg)},
        "joints": list(loop.joints),
        "joint_units": _joint_units(loop.model, loop.joints),
        "faults": fault_entries(loop),
        "residuals": list(loop.residual_names),
        "residual_signatures": loop.residual_rows(),
        "detections": loop.alarm_events,
        "isolations": loop.supervisor.isolations,
        "responses": loop.supervisor.events,
        "response": s.supervisor.effective_response,
    }
    task = loop.task
    if task is not None:
        summary["task"] = _task_summary(loop, columns)
        summary["brakes"] = loop.brake_log
        summary["ik_timing"] = {
            "solves": task.solves,
            "mean_solve_time": task.solve_time / task.solves if task.solves else None,
            "share_of_loop": task.solve_time / wall if wall > 0 else None,
        }
    started = started_faults(loop)
    summary.update(
        run_metrics(
            columns,
            loop.joints,
            started,
            loop.supervisor.isolations,
            s.output.settling_time,
            summary["residual_signatures"],
            band=s.output.recovery_band,
        )
    )
    scores = run_scores(
        columns, started, summary["residual_signatures"], loop.period, *detector_timing(s),
        score_from=s.output.score_from,
    )  # fmt: skip
    summary["fault_free_time"] = scores["fault_free_time"]
    summary["fault_free_alarms"] = scores["fault_free_alarms"]
    summary["fault_free_peak_score"] = scores["fault_free_peak_score"]
    for fid, peak in scores["peak_score"].items():
        summary["metrics"][fid]["peak_score"] = peak
        summary["metrics"][fid]["detection_score"] = scores["detection_score"][fid]
    for f in loop.faults:  # a trigger that never fired: no fault, for every metric
        summary["metrics"].setdefault(str(f.id), dict(NOT_TRIGGERED))
    return summary


def detector_timing(scenario: Any) -> tuple[float, float]:
    """The first bank's detector ``persistence`` and ``startup`` [s], as the threshold
    detector reads them (its defaults where unset); (0, 0) without FDI."""
    if scenario.fdi is None:
        return 0.0, 0.0
    params = scenario.fdi.banks()[0].detector.params()
    return float(params.get("persistence", 0.02)), float(params.get("startup", 0.0))


#: The metrics entry of a fault whose start never fired (it counts as no fault).
NOT_TRIGGERED: dict[str, Any] = {
    "status": "not triggered",
    "detected": None,
    "detection_delay": None,
    "isolated_as": None,
    "isolation_correct": None,
    "isolation_delay": None,
    "residuals_fired": [],
    "peak_score": None,
    "detection_score": None,
    "peak_deviation": None,
    "tool_peak_deviation": None,
    "recovery_time": None,
    "recovery_status": "not triggered",
    "rmse_after_recovery": None,
    "control_effort": None,
}


def started_faults(loop: Any) -> list[Any]:
    """The faults that started, with their actual onset and end [s] (all of them,
    as defined, where no fault has a trigger)."""
    return list(loop.faults) if loop.triggers is None else loop.triggers.resolved()[0]


def fault_entries(loop: Any) -> list[dict[str, Any]]:
    """The summary's ``faults``: each as resolved; a triggered one with its actual
    ``onset`` and ``end`` (null where it never fired) and its ``trigger`` block."""
    entries = {} if loop.triggers is None else loop.triggers.resolved()[1]
    out = []
    for f in loop.faults:
        timed = f.start is None and f.stop is None  # its summary entry stays as it was
        dump = f.model_dump(
            mode="json", by_alias=True, exclude={"start", "stop"} if timed else None
        )
        out.append(dump | entries.get(str(f.id), {}))
    return out


def task_columns(loop: Any, columns: dict[str, np.ndarray]) -> None:
    """``tool.x/y/z`` (the true tool site, from the plant) and ``tool_ref.x/y/z`` (the
    path's position at each tick), appended to the columns."""
    task = loop.task
    assert task is not None
    ref = np.array([task.path_sample(float(t)).position for t in columns["t"]]).reshape(-1, 3)
    for name, block in (("tool", loop.tool_trace[: loop.rows]), ("tool_ref", ref)):
        for i, axis in enumerate("xyz"):
            columns[f"{name}.{axis}"] = block[:, i].copy()


def _task_summary(loop: Any, columns: dict[str, np.ndarray]) -> dict[str, Any]:
    """The summary's ``task`` block (units in anat_mj/record/dictionary.py)."""
    from anat_mj.loop.task_reference import REACHABLE_TOLERANCE
    from anat_mj.task import metrics

    task = loop.task
    assert task is not None
    t = columns["t"]
    tool = np.stack([columns[f"tool.{a}"] for a in "xyz"], axis=1)
    ref = np.stack([columns[f"tool_ref.{a}"] for a in "xyz"], axis=1)
    onsets = [f.onset for f in started_faults(loop)]
    path = task.path
    t_path = t - task.start
    on_path = t_path >= 0
    out: dict[str, Any] = {
        "solver": loop.scenario.ik.solver,
        "ik_rate": loop.scenario.ik.rate,
        "tool_rmse": None,
        "tool_max_error": None,
        "tool_rmse_post_fault": _finite(
            metrics.tool_rmse_post_fault(t, tool, ref, min(onsets) if onsets else None)
        ),
        "completion_tolerance": metrics.DEFAULT_COMPLETION_TOLERANCE,
        "completed": False,
        "iso_ap": None,
        "iso_rp": None,
        "iso_ap_max": None,
        "iso_rp_max": None,
        "iso_cycles": path.cycles,
        "ik_max_error": task.max_position_error,
        "reachable": task.max_position_error <= REACHABLE_TOLERANCE,
        "braked": [b["joint"] for b in loop.brake_log],
        "min_obstacle_distance": None,
        "obstacle_contact_ticks": loop.obstacle_contact_ticks,
        "obstacle_contact": loop.obstacle_contact_ticks > 0,
    }
    if on_path.any():
        t_on, tool_on, ref_on = t_path[on_path], tool[on_path], ref[on_path]
        out["tool_rmse"] = metrics.tool_rmse(tool_on, ref_on)
        out["tool_max_error"] = metrics.tool_max_error(tool_on, ref_on)
        out["completed"] = metrics.completed(t_on, tool_on, path)
        attained = metrics.attained_positions(t_on, tool_on, path)
        stats = metrics.iso9283(path.waypoints, attained)
        for key, values in (("iso_ap", stats.ap), ("iso_rp", stats.rp)):
            out[key] = [_finite(v) for v in values]
            finite = np.isfinite(values).any()
            out[f"{key}_max"] = _finite(float(np.nanmax(values))) if finite else None
    names = obstacle_names(loop.scenario)
    if names:
        q = np.stack([columns[f"q.{j}"] for j in loop.joints], axis=1)
        out["min_obstacle_distance"] = metrics.min_obstacle_distance(loop.model, q, names)
    return out


def _finite(value: float) -> float | None:
    """JSON has no NaN: None for a figure that does not exist."""
    return float(value) if math.isfinite(value) else None
