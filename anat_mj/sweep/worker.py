"""What a worker process does for one run: validate, run, flatten, maybe write.

The function :func:`execute` is the unit both executors ship to their workers. It
never raises for a failure of the run itself: an exception becomes a row with
status ``error`` (its traceback kept in the run directory when one is written).
"""

from __future__ import annotations

import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: Summary keys that are not scalar metrics (lists of events, the injected faults,
#: the scenario's own description) or are not deterministic (wall-clock figures).
SKIPPED_KEYS = frozenset(
    {
        "scenario",
        "seed",
        "status",
        "error",
        "joints",
        "joint_units",
        "modules",
        "faults",
        "detections",
        "isolations",
        "responses",
        "response",
        "residual_signatures",
        "brakes",
        "ik_timing",
        "wall_time",
        "realtime_factor",
        "robot",
    }
)
#: Fields of each injected fault copied to ``fault<i>.<field>`` columns.
FAULT_FIELDS = ("target", "joint", "type", "magnitude", "onset", "profile")
#: Summary keys whose value is a mapping when present (see :func:`flatten`).
MAPPING_KEYS = frozenset(
    {
        "tracking_rmse",
        "tracking_max_error",
        "tracking_rmse_pre_fault",
        "tracking_rmse_post_fault",
        "chattering",
        "control_effort",
        "isolated_as",
    }
)
KEEP_CHOICES = ("none", "failed", "all")


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run (picklable, no open handles).

    Attributes:
        run_id: The run's stable id.
        scenario: The resolved scenario mapping.
        label: ``<sweep file>: run <id> (values)`` for messages.
        runs_dir: Where per-run directories go (``<out>/runs``).
        keep: Write the run directory for ``none``, ``failed`` or ``all`` runs.
        rerun: Record run.rrd for ``none``, ``failed`` or ``all`` kept runs.
        attempt: 1 for the first try, 2 for the retry after a crash.
    """

    run_id: str
    scenario: dict[str, Any]
    label: str
    runs_dir: str
    keep: str = "none"
    rerun: str = "none"
    attempt: int = 1


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """Nested mappings → dotted keys; non-finite floats → None; lists kept.

    A mapping-valued key that is None (``tracking_rmse`` of a run shorter than its
    settling time, ``isolated_as`` of a fault never isolated) gives no column, so
    its per-joint columns stay null rather than gaining a stray parent column.
    """
    if isinstance(value, dict):
        out: dict[str, Any] = {}
        for key, item in value.items():
            if item is None and key in MAPPING_KEYS:
                continue
            out.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
        return out
    if isinstance(value, float) and not math.isfinite(value):
        value = None
    elif hasattr(value, "item") and not isinstance(value, list | tuple):
        value = value.item()  # numpy scalars
    return {prefix: value}


def metric_columns(summary: dict[str, Any]) -> dict[str, Any]:
    """The flattened, deterministic metrics of a summary.json mapping.

    Per-fault columns are keyed by the fault's position in the scenario,
    ``fault<i>.<field>`` (``fault0.detected``, ``fault0.joint``, ``fault0.id``): a key
    made of the fault's id would embed its joint, and sweeping the joint would then
    split one fault's figures over several columns."""
    kept = {k: v for k, v in summary.items() if k not in SKIPPED_KEYS | {"metrics"}}
    metrics = summary.get("metrics") or {}
    per_fault = {}
    for i, fault in enumerate(summary.get("faults") or []):
        fid = str(fault.get("id"))
        fields = {"id": fid, **{k: fault.get(k) for k in FAULT_FIELDS if k in fault}}
        units = summary.get("joint_units") or {}
        if fault.get("joint") in units:  # m on a lift, rad on a hinge: q1 is either
            fields["joint_unit"] = units[fault["joint"]]
        per_fault[f"fault{i}"] = {**fields, **(metrics.get(fid) or {})}
    return flatten({**per_fault, **kept})


def _wanted(policy: str, failed: bool) -> bool:
    return policy == "all" or (policy == "failed" and failed)


def _write_run(task: RunTask, scenario: Any, result: Any, tb: str | None) -> None:
    import yaml

    out = Path(task.runs_dir) / task.run_id
    failed = result is None or result.status != "ok"
    if result is not None:
        from anat_mj.loop.runner import write_result

        write_result(
            result,
            out,
            record=_wanted(task.rerun, failed),
            scenario_yaml=yaml.safe_dump(task.scenario, sort_keys=False),
            body_rate_hz=scenario.output.body_rate_hz,
        )
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.yaml").write_text(yaml.safe_dump(task.scenario, sort_keys=False))
    if tb is not None:
        (out / "error.txt").write_text(tb)


def execute(task: RunTask) -> dict[str, Any]:
    """Run one task; return ``{status, error, wall_time, metrics: {...}}``."""
    from anat_mj.config.limits import VALIDATED
    from anat_mj.config.scenario import parse_scenario
    from anat_mj.loop.runner import run_scenario

    t0 = time.perf_counter()
    scenario = result = tb = None
    try:
        # validate_points checked limits and calibrations before any run started
        scenario = parse_scenario(task.scenario, task.label, checks=VALIDATED)
        result = run_scenario(scenario)
        row = {
            "status": result.status,
            "error": result.summary.get("error"),
            "metrics": metric_columns(result.summary),
        }
    except Exception as exc:  # a bug in a stage must not take the sweep down
        tb = traceback.format_exc()
        row = {"status": "error", "error": f"{type(exc).__name__}: {exc}", "metrics": {}}
    row["wall_time"] = time.perf_counter() - t0
    if _wanted(task.keep, row["status"] != "ok"):
        try:
            _write_run(task, scenario, result, tb)
        except Exception as exc:
            row["error"] = f"{row['error'] or ''} (run directory not written: {exc})".strip()
    return row
