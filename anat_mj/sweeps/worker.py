"""What a worker process does for one run, or one lockstep batch of runs: validate,
run, flatten, maybe write.

A unit of work is a :class:`RunTask` (one run, :func:`execute`) or a
:class:`BatchTask` (several compatible runs stepped in lockstep by
:func:`anat_mj.loop.batch.run_batch`, :func:`execute_batch`); :func:`run_unit` is the
function both executors ship to their workers, one row per run either way. Neither
raises for a failure of a run itself: an exception becomes a row with status
``error`` (its traceback kept in the run directory when one is written).
"""

from __future__ import annotations

import math
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from anat_mj.config.limits import VALIDATED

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
        # per fault and in recovery_band (anat_mj/record/recovery.py)
        "peak_deviation",
        "rmse_after_recovery",
        "band",
        "limit",
    }
)
KEEP_CHOICES = ("none", "failed", "all")
#: Runs per lockstep batch unless --batch says otherwise: on 64 ch4 FTC runs a batch
#: of 32 measured 3.26× the throughput of the runs one by one, 16 2.63× (docs/sweeps.md,
#: "Default"), with the same results bit for bit; 32 ch4 FTC worlds of 40 s record
#: about 540 MB of columns in a worker.
DEFAULT_BATCH = 32

__all__ = [
    "DEFAULT_BATCH",
    "FAULT_FIELDS",
    "KEEP_CHOICES",
    "MAPPING_KEYS",
    "SKIPPED_KEYS",
    "BatchTask",
    "RunTask",
    "Unit",
    "error_row",
    "execute",
    "execute_batch",
    "flatten",
    "metric_columns",
    "run_unit",
    "unit_tasks",
]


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


@dataclass(frozen=True)
class BatchTask:
    """Several runs shipped to one worker as one unit and stepped in lockstep.

    The driver groups only compatible runs (:func:`anat_mj.sweeps.driver.structure_key`:
    one control period, one robot); every task is on its first attempt, since a
    crashed or timed-out batch is retried run by run as single tasks.

    Attributes:
        tasks: The runs, in point order (at least one).
    """

    tasks: tuple[RunTask, ...]

    def __post_init__(self) -> None:
        if not self.tasks:
            raise ValueError("BatchTask: expected at least one task, got none")

    @property
    def attempt(self) -> int:
        """The attempt of its tasks (1: batches are never retried as batches)."""
        return max(t.attempt for t in self.tasks)

    @property
    def run_id(self) -> str:
        """The first run's id followed by the batch size, for keys and messages."""
        return f"{self.tasks[0].run_id}+{len(self.tasks) - 1}"


#: What an executor accepts: one run, or one batch of runs.
Unit = RunTask | BatchTask


def unit_tasks(unit: Unit) -> tuple[RunTask, ...]:
    """The runs of a unit of work, in order (a single task: itself)."""
    return unit.tasks if isinstance(unit, BatchTask) else (unit,)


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
    units = summary.get("joint_units") or {}
    per_fault = {}
    for i, fault in enumerate(summary.get("faults") or []):
        fid = str(fault.get("id"))
        fields = {"id": fid, **{k: fault.get(k) for k in FAULT_FIELDS if k in fault}}
        if fault.get("joint") in units:  # m on a lift, rad on a hinge: q1 is either
            fields["joint_unit"] = units[fault["joint"]]
        per_fault[f"fault{i}"] = {**fields, **(metrics.get(fid) or {})}
    return flatten({**per_fault, **kept})


def _wanted(policy: str, failed: bool) -> bool:
    return policy == "all" or (policy == "failed" and failed)


def _write_run(task: RunTask, result: Any, tb: str | None) -> None:
    import yaml

    out = Path(task.runs_dir) / task.run_id
    failed = result is None or result.status != "ok"
    text = yaml.safe_dump(task.scenario, sort_keys=False)
    if result is not None:  # its body_rate_hz is the scenario's already
        result.scenario_yaml = text
        result.save(out, record=_wanted(task.rerun, failed))
    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.yaml").write_text(text)
    if tb is not None:
        (out / "error.txt").write_text(tb)


def _result_row(result: Any) -> dict[str, Any]:
    return {
        "status": result.status,
        "error": result.summary.get("error"),
        "metrics": metric_columns(result.summary),
    }


def error_row(exc: BaseException) -> dict[str, Any]:
    """The row of a run that raised ``exc``: status ``error``, the exception named."""
    return {"status": "error", "error": f"{type(exc).__name__}: {exc}", "metrics": {}}


def _finish(
    task: RunTask, row: dict[str, Any], seconds: float, result: Any, tb: str | None
) -> dict[str, Any]:
    """``row`` with its ``wall_time`` [s] set, after writing the run directory if
    ``task.keep`` wants it; a failure to write goes into the row's ``error`` rather
    than up."""
    row["wall_time"] = seconds
    if _wanted(task.keep, row["status"] != "ok"):
        try:
            _write_run(task, result, tb)
        except Exception as exc:
            row["error"] = f"{row['error'] or ''} (run directory not written: {exc})".strip()
    return row


def execute(task: RunTask) -> dict[str, Any]:
    """Run one task; return ``{status, error, wall_time, metrics: {...}}``."""
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.validate import parse_scenario

    t0 = time.perf_counter()
    result = tb = None
    try:
        # validate_points checked limits and calibrations before any run started
        scenario = parse_scenario(task.scenario, task.label, checks=VALIDATED)
        result = run_scenario(scenario)
        row = _result_row(result)
    except Exception as exc:  # a bug in a stage must not take the sweep down
        tb = traceback.format_exc()
        row = error_row(exc)
    return _finish(task, row, time.perf_counter() - t0, result, tb)


def execute_batch(batch: BatchTask) -> list[dict[str, Any]]:
    """Run a batch in lockstep; return one row per task, in order, each as
    :func:`execute` returns it for that task alone.

    Each scenario is parsed as :func:`execute` parses it; one that fails becomes its
    own ``error`` row and the others still run. The parsed ones go to
    :func:`anat_mj.loop.batch.run_batch`, whose results equal ``run_scenario``'s bit
    for bit, so the rows' status, error and metrics are those of :func:`execute`. A
    row's ``wall_time`` is that run's share: its own parsing and flattening, plus the
    batch's elapsed time split in proportion to its world's share of the ticks (each
    tick's time split evenly among the worlds live at it; the run directory's writing
    is left out, as in :func:`execute`).
    Should ``run_batch`` itself raise (a bug in a stage, or in the batch), every
    parsed task is run again alone with :func:`execute`, so each run still gets its
    own row and its own traceback.

    Args:
        batch: Compatible runs (one control period).

    Returns:
        ``{status, error, wall_time, metrics}`` per task, in the batch's order.
    """
    from anat_mj.loop.batch import run_batch
    from anat_mj.loop.validate import parse_scenario

    rows: dict[int, dict[str, Any]] = {}  # by position
    parsed: list[tuple[int, Any, float]] = []  # (position, scenario, parse seconds)
    for i, task in enumerate(batch.tasks):
        t0 = time.perf_counter()
        try:
            scenario = parse_scenario(task.scenario, task.label, checks=VALIDATED)
        except Exception as exc:
            seconds = time.perf_counter() - t0
            rows[i] = _finish(task, error_row(exc), seconds, None, traceback.format_exc())
            continue
        parsed.append((i, scenario, time.perf_counter() - t0))
    if parsed:
        t0 = time.perf_counter()
        try:
            results = run_batch([scenario for _, scenario, _ in parsed])
        except Exception:  # a stage bug: each run alone, with its own traceback
            print(
                f"anat-mj sweep: run_batch failed for batch {batch.run_id}; running its "
                f"{len(parsed)} runs one by one:\n{traceback.format_exc()}",
                file=sys.stderr,
            )
            for i, _, _ in parsed:
                rows[i] = execute(batch.tasks[i])
            return [rows[i] for i in sorted(rows)]
        elapsed = time.perf_counter() - t0
        shares = [float(r.summary.get("wall_time") or 0.0) for r in results]
        total = sum(shares)
        for (i, _, parse_s), result, share in zip(parsed, results, shares, strict=True):
            t1 = time.perf_counter()
            task, tb = batch.tasks[i], None
            try:
                row = _result_row(result)
            except Exception as exc:
                tb = traceback.format_exc()
                row = error_row(exc)
            portion = share / total if total > 0 else 1.0 / len(parsed)
            seconds = parse_s + elapsed * portion + (time.perf_counter() - t1)
            rows[i] = _finish(task, row, seconds, result, tb)
    return [rows[i] for i in sorted(rows)]


def run_unit(unit: Unit) -> list[dict[str, Any]]:
    """One row per run of ``unit``: :func:`execute` for a :class:`RunTask`,
    :func:`execute_batch` for a :class:`BatchTask` (what the executors' workers call)."""
    if isinstance(unit, BatchTask):
        return execute_batch(unit)
    return [execute(unit)]
