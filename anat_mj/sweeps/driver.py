"""The sweep driver: groups runs into lockstep batches (``--batch``), keeps the
executor busy, retries crashed runs once, journals every finished row, shows
progress, and stops cleanly on Ctrl-C.

The same loop serves the local pool and Dask (anat_mj.sweeps.executors).
"""

from __future__ import annotations

import contextlib
import json
import math
import sys
import threading
import time
from collections import deque
from collections.abc import Hashable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pyarrow as pa

from anat_mj.config.scenario import Scenario
from anat_mj.sweeps.executors import Executor, LocalPool, Outcome, default_jobs
from anat_mj.sweeps.results import ResultsStore, read_journal, write_manifest
from anat_mj.sweeps.spec import RunPoint, Sweep, SweepError, is_int
from anat_mj.sweeps.worker import DEFAULT_BATCH, BatchTask, RunTask, Unit, unit_tasks

__all__ = [
    "DEFAULT_BATCH",
    "MAX_ATTEMPTS",
    "SweepOptions",
    "SweepReport",
    "batch_size",
    "control_period",
    "group_batches",
    "make_executor",
    "observer_label",
    "run_sweep",
    "structure_key",
]

#: Attempts per run when its worker crashes (the first try and one retry).
MAX_ATTEMPTS = 2


@dataclass
class SweepOptions:
    """How to run a sweep (the CLI flags).

    Attributes:
        out: The sweep directory.
        jobs: Local worker processes (None: every core).
        scheduler: A Dask scheduler address or ``local:N``; None for the local pool.
        resume: Skip run ids already in the directory's journal.
        retry_failed: With resume, run again the ids whose row is not ``ok``.
        timeout: Seconds per run; None for no limit.
        keep_runs: Per-run directories for ``none``, ``failed`` or ``all`` runs.
        rerun: run.rrd recordings for ``none``, ``failed`` or ``all`` kept runs.
        progress: Show a progress bar (None: when stderr is a terminal).
        flush_every: Seconds between rewrites of results.parquet.
        tasks_per_worker: Replace a local worker after this many runs (0: never).
        batch: At most this many compatible runs (:func:`structure_key`) stepped in
            lockstep in one worker, as one unit of work; 1 runs each run alone.
    """

    out: Path
    jobs: int | None = None
    scheduler: str | None = None
    resume: bool = False
    retry_failed: bool = False
    timeout: float | None = 3600.0
    keep_runs: str = "none"
    rerun: str = "none"
    progress: bool | None = None
    flush_every: float = 10.0
    tasks_per_worker: int = 0
    batch: int = DEFAULT_BATCH

    def __post_init__(self) -> None:
        if not is_int(self.batch, 1):
            raise SweepError(f"--batch: expected an integer >= 1, got {self.batch!r}")


@dataclass
class SweepReport:
    """Counts of a finished (or interrupted) sweep."""

    total: int
    skipped: int
    ok: int = 0
    failed: int = 0
    retried: int = 0
    interrupted: bool = False
    wall_time: float = 0.0


#: The columns that follow the run id and the swept axes at the head of the table.
_ROW_COLUMNS = ("scenario", "observer", "status", "error", "wall_time", "attempts")


def make_executor(options: SweepOptions) -> Executor:
    """The local pool, or Dask when a scheduler is given."""
    if options.scheduler:
        from anat_mj.sweeps.dask_pool import DaskPool

        return DaskPool(options.scheduler, timeout=options.timeout)
    jobs = options.jobs or default_jobs()
    return LocalPool(jobs, timeout=options.timeout, tasks_per_worker=options.tasks_per_worker)


#: Observer keys already named by its residuals (``stw_uio.dos.tau2``) or not tuning.
_UNLABELLED = {"type", "scheme", "residual", "qhat0", "qdhat0"}


def observer_label(scenario: dict[str, Any]) -> str | None:
    """``fdi.observer.type``, with its tuning parameters when any is set:
    ``stw_uio`` or ``stw_uio(filter_tau=0.5)``; None without an observer. Summaries
    and signature tables then keep differently tuned observers apart."""
    fdi = scenario.get("fdi")
    config = fdi.get("observer") if isinstance(fdi, dict) else None
    if not isinstance(config, dict) or "type" not in config:
        return None
    tuning = ", ".join(f"{k}={v}" for k, v in sorted(config.items()) if k not in _UNLABELLED)
    return f"{config['type']}({tuning})" if tuning else str(config["type"])


def _row(point: RunPoint, outcome: Outcome) -> dict[str, Any]:
    """A run's row: the columns every row has, whatever became of the run, then the
    worker's metrics."""
    result = outcome.row if outcome.kind == "done" else None
    if result is None:
        status = "timeout" if outcome.kind == "timeout" else "crashed"
        result = {"status": status, "error": outcome.error, "wall_time": None, "metrics": {}}
    return {
        "run_id": point.run_id,
        **point.values,
        "scenario": point.scenario.get("name"),
        "observer": observer_label(point.scenario),
        "status": result["status"],
        "error": result["error"],
        "wall_time": result["wall_time"],
        "attempts": outcome.task.attempt,
        **result["metrics"],
    }


def _prepare_out(sweep: Sweep, points: list[RunPoint], options: SweepOptions) -> None:
    out = options.out
    if out.exists() and not out.is_dir():
        raise SweepError(f"--out {out}: exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    if not options.resume and read_journal(out / "results.jsonl"):
        raise SweepError(
            f"--out {out}: holds results of an earlier sweep; pass --resume to continue "
            "it, or choose another --out"
        )
    write_manifest(
        out,
        {
            "name": sweep.name,
            "source": sweep.source,
            "axes": sweep.axes,
            "group_by": sweep.default_group_by,
            "runs": len(points),
        },
    )
    with contextlib.suppress(OSError):  # an in-memory sweep has no file
        (out / "sweep.yaml").write_text(Path(sweep.source).read_text())


def _default(field: str) -> Any:
    return Scenario.model_fields[field].get_default(call_default_factory=True)


def control_period(scenario: dict[str, Any]) -> float:
    """The control period [s] of a resolved scenario mapping: ``timestep`` times
    ``substeps``, as :class:`~anat_mj.config.scenario.Scenario` computes them, with the
    schema's defaults for keys the mapping leaves out (rounded to 1e-12 s, as
    :func:`~anat_mj.loop.batch.run_batch` compares them)."""
    timestep = scenario.get("timestep")
    timestep = _default("timestep") if timestep is None else float(timestep)
    period = scenario.get("control_period", _default("control_period"))
    view = SimpleNamespace(timestep=timestep, control_period=period)
    substeps = Scenario.substeps.fget(view)  # the schema's own rule, not a copy
    return round(timestep * substeps, 12)


def structure_key(scenario: dict[str, Any]) -> Hashable:
    """Which runs may share a lockstep batch: those with equal keys.

    Today ``(control period, robot)``: :func:`~anat_mj.loop.batch.run_batch` needs one
    control period (:func:`control_period`), and one robot (the ``robot`` mapping,
    the schema's default robot when it is left out) keeps a batch's worlds the same
    model. Inside a batch, :func:`~anat_mj.loop.batch.run_batch` steps the worlds of one
    :func:`anat_mj.loop.batch.structure_key` (the same stages with the same parameters)
    as one world axis, one such group after another; anything the key leaves out may
    differ within a batch (faults, stages, gains, seeds, references, noise, durations).

    Args:
        scenario: A resolved, validated scenario mapping (``RunPoint.scenario``).

    Returns:
        A hashable key, equal for runs that may be stepped together.
    """
    robot = scenario.get("robot")
    if robot is None:
        robot = _default("robot").model_dump(exclude_unset=True)
    return control_period(scenario), json.dumps(robot, sort_keys=True, default=str)


def batch_size(batch: int, runs: int, workers: int) -> int:
    """The batch size used: ``--batch``, lowered so that ``runs`` still make at least
    one batch per worker (a small sweep is not one batch on one worker)."""
    return max(1, min(batch, math.ceil(runs / max(1, workers))))


def group_batches(points: Sequence[RunPoint], size: int) -> list[list[RunPoint]]:
    """Points in batches of at most ``size`` with one :func:`structure_key` each.

    Points keep their order within a batch, and batches are ordered by their first
    point; a point joins the open batch of its key (so interleaved keys still fill
    their batches), which is emitted when full. ``size`` 1 gives one point per batch,
    in order.

    Raises:
        SweepError: ``size`` below 1.
    """
    if size < 1:
        raise SweepError(f"--batch: expected an integer >= 1, got {size!r}")
    batches: list[list[RunPoint]] = []
    open_by_key: dict[Hashable, list[RunPoint]] = {}
    for point in points:
        key = structure_key(point.scenario)
        group = open_by_key.setdefault(key, [])
        if not group:
            batches.append(group)  # placed by its first point
        group.append(point)
        if len(group) >= size:
            del open_by_key[key]
    return batches


def run_sweep(
    sweep: Sweep, points: list[RunPoint], options: SweepOptions, executor: Executor | None = None
) -> SweepReport:
    """Run every point not yet done; rows go to ``options.out`` as runs finish.

    Points must already be validated (anat_mj.sweeps.validate).
    """
    from tqdm import tqdm

    t0 = time.perf_counter()
    _prepare_out(sweep, points, options)
    first = ["run_id", *sweep.axes, *_ROW_COLUMNS]
    store = ResultsStore(options.out, [p.run_id for p in points], first, options.flush_every)
    done = store.finished_ids(options.retry_failed) if options.resume else set()
    todo = [p for p in points if p.run_id not in done]
    report = SweepReport(total=len(points), skipped=len(points) - len(todo))
    by_id = {p.run_id: p for p in todo}
    if todo:
        _warm_table_writer()
    executor = executor or (make_executor(options) if todo else None)
    size = batch_size(options.batch, len(todo), executor.capacity if executor else 1)
    queue: deque[Unit] = deque(_unit(b, sweep, options) for b in group_batches(todo, size))
    progress = tqdm(
        total=len(points),
        initial=report.skipped,
        unit="run",
        file=sys.stderr,
        disable=None if options.progress is None else not options.progress,
        dynamic_ncols=True,
    )
    # run id -> its unit, until the run's outcome is back: capacity counts the units
    # in flight, while outcomes come one per run
    pending: dict[str, Unit] = {}

    def refill() -> None:
        while queue and len({id(u) for u in pending.values()}) < executor.capacity:
            unit = queue.popleft()
            pending.update((t.run_id, unit) for t in unit_tasks(unit))
            executor.submit(unit)

    rows: list[dict[str, Any]] = []  # finished, not yet in the store

    def store_rows() -> None:
        while rows:
            row = rows[0]
            store.append(row)
            del rows[0]  # after the append: an interrupt in between journals it twice, not never
            report.ok += row["status"] == "ok"
            report.failed += row["status"] != "ok"
            progress.set_postfix(ok=report.ok, failed=report.failed, refresh=False)
            progress.update(1)

    try:
        while queue or pending:
            refill()
            retries: list[RunTask] = []
            for outcome in executor.poll(0.5):
                task = outcome.task
                batched = len(unit_tasks(pending.pop(task.run_id))) > 1
                if (outcome.kind == "crashed" and task.attempt < MAX_ATTEMPTS) or (
                    batched and outcome.kind in ("crashed", "timeout")
                ):  # a batch's runs are retried alone: a crash then names one run
                    retries.append(replace(task, attempt=task.attempt + 1))
                    report.retried += 1
                    continue
                rows.append(_row(by_id[task.run_id], outcome))
            queue.extendleft(reversed(retries))  # next, in their order
            refill()  # before the rows: a table rewrite must not leave a worker idle
            store_rows()
    except KeyboardInterrupt:
        report.interrupted = True
        store_rows()  # what had come back is kept
        if executor is not None:
            executor.abort()
            executor = None
    finally:
        progress.close()
        if executor is not None:
            executor.close()
        store.close()
    report.wall_time = time.perf_counter() - t0
    return report


def _warm_table_writer() -> None:
    """Let pyarrow load what its first conversion loads (pandas, about 0.3 s) in a
    background thread while the workers start: at -j 1 on an idle core, at -j N beside
    the workers' own imports, and not on the sweep's clock when the first rows come
    (with one batch per worker, near its end)."""
    threading.Thread(target=pa.array, args=([0.0],), name="anat-mj-table-warmup").start()


def _unit(batch: list[RunPoint], sweep: Sweep, options: SweepOptions) -> Unit:
    tasks = tuple(
        RunTask(
            run_id=p.run_id,
            scenario=p.scenario,
            label=f"{sweep.source}: {p.label()}",
            runs_dir=str(options.out / "runs"),
            keep=options.keep_runs,
            rerun=options.rerun,
        )
        for p in batch
    )
    return tasks[0] if len(tasks) == 1 else BatchTask(tasks)
