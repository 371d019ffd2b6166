"""The sweep driver: keeps the executor busy, retries crashed runs once, journals
every finished row, shows progress, and stops cleanly on Ctrl-C.

The same loop serves the local pool and Dask (anat_mj.sweep.executors).
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from anat_mj.sweep.executors import Executor, LocalPool, Outcome, default_jobs
from anat_mj.sweep.results import ResultsStore, read_journal, write_manifest
from anat_mj.sweep.spec import RunPoint, Sweep, SweepError
from anat_mj.sweep.worker import RunTask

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


def make_executor(options: SweepOptions) -> Executor:
    """The local pool, or Dask when a scheduler is given."""
    if options.scheduler:
        from anat_mj.sweep.dask_pool import DaskPool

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
    tuning = {k: v for k, v in sorted(config.items()) if k not in _UNLABELLED}
    if not tuning:
        return str(config["type"])
    return f"{config['type']}({', '.join(f'{k}={v}' for k, v in tuning.items())})"


def base_row(point: RunPoint) -> dict[str, Any]:
    """The columns every row has, whatever became of the run."""
    observer = observer_label(point.scenario)
    return {
        "run_id": point.run_id,
        **point.values,
        "scenario": point.scenario.get("name"),
        "observer": observer,
    }


def _row(point: RunPoint, outcome: Outcome) -> dict[str, Any]:
    row = base_row(point)
    if outcome.kind == "done" and outcome.row is not None:
        result = outcome.row
        row.update(
            status=result["status"],
            error=result["error"],
            wall_time=result["wall_time"],
            attempts=outcome.task.attempt,
        )
        row.update(result["metrics"])
    else:
        status = "timeout" if outcome.kind == "timeout" else "crashed"
        row.update(
            status=status, error=outcome.error, wall_time=None, attempts=outcome.task.attempt
        )
    return row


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


class _Progress:
    def __init__(self, total: int, initial: int, enabled: bool | None) -> None:
        from tqdm import tqdm

        disable = None if enabled is None else not enabled
        self.bar = tqdm(
            total=total,
            initial=initial,
            unit="run",
            file=sys.stderr,
            disable=disable,
            dynamic_ncols=True,
        )
        self.ok = self.failed = 0

    def update(self, status: str) -> None:
        if status == "ok":
            self.ok += 1
        else:
            self.failed += 1
        self.bar.set_postfix(ok=self.ok, failed=self.failed, refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def run_sweep(
    sweep: Sweep, points: list[RunPoint], options: SweepOptions, executor: Executor | None = None
) -> SweepReport:
    """Run every point not yet done; rows go to ``options.out`` as runs finish.

    Points must already be validated (anat_mj.sweep.validate).
    """
    t0 = time.perf_counter()
    _prepare_out(sweep, points, options)
    first = [
        "run_id",
        *sweep.axes,
        "scenario",
        "observer",
        "status",
        "error",
        "wall_time",
        "attempts",
    ]
    store = ResultsStore(options.out, [p.run_id for p in points], first, options.flush_every)
    done = store.finished_ids(options.retry_failed) if options.resume else set()
    todo = [p for p in points if p.run_id not in done]
    report = SweepReport(total=len(points), skipped=len(points) - len(todo))
    by_id = {p.run_id: p for p in todo}
    queue = deque(_task(p, sweep, options) for p in todo)
    progress = _Progress(len(points), report.skipped, options.progress)
    executor = executor or (make_executor(options) if todo else None)
    in_flight = 0
    try:
        while queue or in_flight:
            while queue and in_flight < executor.capacity:
                executor.submit(queue.popleft())
                in_flight += 1
            for outcome in executor.poll(0.5):
                in_flight -= 1
                task = outcome.task
                if outcome.kind == "crashed" and task.attempt < MAX_ATTEMPTS:
                    queue.appendleft(_retry(task))
                    report.retried += 1
                    continue
                row = _row(by_id[task.run_id], outcome)
                store.append(row)
                progress.update(row["status"])
                report.ok += row["status"] == "ok"
                report.failed += row["status"] != "ok"
    except KeyboardInterrupt:
        report.interrupted = True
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


def _task(point: RunPoint, sweep: Sweep, options: SweepOptions) -> RunTask:
    return RunTask(
        run_id=point.run_id,
        scenario=point.scenario,
        label=f"{sweep.source}: {point.label()}",
        runs_dir=str(options.out / "runs"),
        keep=options.keep_runs,
        rerun=options.rerun,
    )


def _retry(task: RunTask) -> RunTask:
    from dataclasses import replace

    return replace(task, attempt=task.attempt + 1)
