"""Executors: where runs execute. One driver (anat_mj.sweeps.driver) talks to both
through the same three calls: ``submit(unit)``, ``poll(timeout) -> [Outcome]`` and
``close()``/``abort()``; ``capacity`` says how many units to keep in flight.

A unit is a :class:`~anat_mj.sweeps.worker.RunTask` (one run) or a
:class:`~anat_mj.sweeps.worker.BatchTask` (``--batch``: several runs in lockstep in one
worker); either way ``poll`` returns one :class:`Outcome` per run, all of a unit's
together. A unit's time limit is ``timeout`` times its number of runs. A batch that
crashes or times out gives each of its runs that outcome; the driver then retries them
one by one, so a crash is attributed to exactly one run on the retry.

:class:`LocalPool` keeps ``-j`` worker processes of its own (spawned, never forked:
MuJoCo and tqdm's thread do not survive a fork well). Each worker runs one unit at a
time, so a death is attributed to exactly the unit it was running, and a unit past its
timeout is ended by killing its worker; a fresh worker replaces either.
``concurrent.futures.ProcessPoolExecutor`` can do neither: a dead worker breaks the
whole pool and fails every future in flight, and a running future cannot be stopped.

:class:`DaskPool` submits the same task function to a distributed cluster.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import sys
import time
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any, Protocol

from anat_mj.errors import AnatError
from anat_mj.sweeps.worker import RunTask, Unit, run_unit, unit_tasks

__all__ = [
    "START_GRACE",
    "Executor",
    "ExecutorError",
    "LocalPool",
    "Outcome",
    "default_jobs",
    "timed_out_message",
    "unit_outcomes",
    "unit_timeout",
]

#: Extra seconds a worker may take to start before its first task's clock runs.
START_GRACE = 60.0


class ExecutorError(AnatError, RuntimeError):
    """The executor could not be started (a bad --scheduler, no cluster there)."""


@dataclass
class Outcome:
    """What became of one submitted run (a batch gives one Outcome per run).

    Attributes:
        task: The run's task as submitted (inside its batch, for a batch).
        kind: ``done`` (``row`` holds the worker's result), ``crashed`` (the worker
            died or was lost, during the run or during its batch) or ``timeout``.
        row: The worker's result for ``done``.
        error: What happened, for ``crashed`` and ``timeout``.
    """

    task: RunTask
    kind: str
    row: dict[str, Any] | None = None
    error: str | None = None


class Executor(Protocol):
    """Where units of work run; ``capacity`` units at a time."""

    capacity: int

    def submit(self, unit: Unit) -> None: ...
    def poll(self, timeout: float) -> list[Outcome]: ...
    def close(self) -> None: ...
    def abort(self) -> None: ...


def _worker_main(conn: Connection) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver owns Ctrl-C
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            # Told to stop: exit without the interpreter's teardown. Freeing every module
            # and a run's arrays took 0.1–0.2 s per worker, on the sweep's clock at each
            # close. The worker holds nothing that needs it: its rows went back over the
            # pipe, and the run directories it wrote are closed.
            conn.close()
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(0)
        conn.send(("start", task.run_id))
        conn.send(("done", run_unit(task)))


def unit_timeout(timeout: float | None, unit: Unit) -> float | None:
    """A unit's time limit [s]: ``timeout`` per run, times its runs (None: none)."""
    return None if timeout is None else timeout * len(unit_tasks(unit))


def unit_outcomes(unit: Unit, kind: str, error: str) -> list[Outcome]:
    """One outcome of ``kind`` for each run of the unit, with the same error."""
    return [Outcome(t, kind, error=error) for t in unit_tasks(unit)]


def timed_out_message(limit: float | None, unit: Unit) -> str:
    """The error of a unit that ran past its limit [s]."""
    n = len(unit_tasks(unit))
    return f"timed out after {limit} s" + (f" (a batch of {n} runs)" if n > 1 else "")


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"worker process killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"worker process killed by signal {-exitcode}"
    return f"worker process died (exit code {exitcode})"


@dataclass
class _Worker:
    process: Any
    conn: Connection
    task: Unit | None = None
    since: float = 0.0
    started: float | None = None
    served: int = 0


class LocalPool:
    """``jobs`` spawned worker processes, one unit (a run or a batch) each at a time.

    Args:
        jobs: Worker processes (and units in flight).
        timeout: Seconds a run may take once started (a batch: times its runs);
            None for no limit.
        tasks_per_worker: Replace a worker after this many runs (0: never); 1
            gives every run a fresh process, at the cost of a start-up per run.
    """

    def __init__(self, jobs: int, timeout: float | None = None, tasks_per_worker: int = 0):
        if jobs < 1:
            raise ExecutorError(f"-j: expected at least 1 worker, got {jobs}")
        self.capacity = jobs
        self.timeout = timeout
        self.tasks_per_worker = tasks_per_worker
        self._ctx = mp.get_context("spawn")
        self._workers: list[_Worker] = []

    def _spawn(self) -> _Worker:
        parent, child = self._ctx.Pipe()
        process = self._ctx.Process(target=_worker_main, args=(child,), daemon=True)
        with _single_threaded_numerics():
            process.start()
        child.close()
        worker = _Worker(process, parent)
        self._workers.append(worker)
        return worker

    def submit(self, task: Unit) -> None:
        idle = next((w for w in self._workers if w.task is None), None)
        if idle is None:
            if len(self._workers) >= self.capacity:
                raise ExecutorError("submit with every worker busy")
            idle = self._spawn()
        idle.task, idle.since, idle.started = task, time.monotonic(), None
        idle.conn.send(task)

    def _retire(self, worker: _Worker, kill: bool = False, told: bool = False) -> None:
        self._workers.remove(worker)
        if kill:
            worker.process.kill()
        elif not told:
            with contextlib.suppress(OSError):
                worker.conn.send(None)
        worker.process.join(5)
        if worker.process.is_alive():
            worker.process.kill()
            worker.process.join()
        worker.conn.close()

    def _deadline(self, w: _Worker) -> float | None:
        limit = unit_timeout(self.timeout, w.task) if w.task is not None else None
        if limit is None:
            return None
        return (w.started or w.since + START_GRACE) + limit

    def _receive(self, w: _Worker, out: list[Outcome]) -> None:
        while w.task is not None and w.conn.poll():
            try:
                kind, payload = w.conn.recv()
            except (EOFError, OSError):
                break
            if kind == "start":
                w.started = time.monotonic()
                continue
            tasks = unit_tasks(w.task)
            out.extend(Outcome(t, "done", row=r) for t, r in zip(tasks, payload, strict=True))
            w.task, w.served = None, w.served + len(tasks)
            if self.tasks_per_worker and w.served >= self.tasks_per_worker:
                self._retire(w)

    def poll(self, timeout: float) -> list[Outcome]:
        busy = [w for w in self._workers if w.task is not None]
        if not busy:
            time.sleep(min(timeout, 0.05))
            return []
        now = time.monotonic()
        deadlines = [d for w in busy if (d := self._deadline(w)) is not None]
        wait_for = min([timeout, *(max(0.0, d - now) for d in deadlines)])
        wait([x for w in busy for x in (w.conn, w.process.sentinel)], timeout=wait_for)
        out: list[Outcome] = []
        for w in busy:
            self._receive(w, out)
            if w.task is None:
                continue
            if not w.process.is_alive():
                out.extend(unit_outcomes(w.task, "crashed", _death(w.process.exitcode)))
                self._retire(w, kill=True)
            elif (d := self._deadline(w)) is not None and time.monotonic() >= d:
                limit = unit_timeout(self.timeout, w.task)
                out.extend(unit_outcomes(w.task, "timeout", timed_out_message(limit, w.task)))
                self._retire(w, kill=True)
        return out

    def close(self) -> None:
        # every idle worker is told to stop first, so they exit side by side, not one
        # after the other's join
        for w in self._workers:
            if w.task is None:
                with contextlib.suppress(OSError):
                    w.conn.send(None)
        for w in list(self._workers):
            self._retire(w, kill=w.task is not None, told=True)

    def abort(self) -> None:
        for w in list(self._workers):
            self._retire(w, kill=True)


#: Thread-pool sizes of the numeric libraries a worker loads. A run is one thread of
#: small matrices, so -j N workers each starting an N-thread BLAS pool would only
#: oversubscribe the cores; Dask's nanny sets the same variables for its workers.
_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@contextlib.contextmanager
def _single_threaded_numerics():
    """Start a spawned worker with one-thread BLAS/OpenMP pools, unless the user set
    them: a spawned child reads them when it imports numpy, so they are set only
    around ``Process.start`` and the driver's own environment is left as it was."""
    added = [k for k in _THREAD_VARIABLES if k not in os.environ]
    os.environ.update(dict.fromkeys(added, "1"))
    try:
        yield
    finally:
        for key in added:
            os.environ.pop(key, None)


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1
