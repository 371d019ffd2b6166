"""The Dask executor: the same tasks and outcomes as :class:`LocalPool`, on a
distributed cluster (``--scheduler tcp://host:8786``) or a LocalCluster started here
(``--scheduler local:N``: N worker processes of one thread each).

Crash handling. When a worker process dies, the scheduler reschedules its tasks up to
``distributed.scheduler.allowed-failures`` times before failing them with
KilledWorker. The LocalCluster started here sets it to 0, so the driver's own
retry-once rule applies exactly as for the local pool; on an external cluster the
cluster's setting applies first, then the driver retries once more.

Timeouts. A Dask task cannot be stopped once running; a run past its timeout is
recorded as ``timeout`` and its future cancelled, but its worker thread runs on. A
batch (``--batch``) is one Dask task whose limit is the timeout times its runs.
"""

from __future__ import annotations

import logging
import time
from typing import Any

from anat_mj.sweeps.executors import (
    ExecutorError,
    Outcome,
    default_jobs,
    timed_out_message,
    unit_outcomes,
    unit_timeout,
)
from anat_mj.sweeps.worker import Unit, error_row, run_unit, unit_tasks

__all__ = ["DaskPool"]


class DaskPool:
    """Runs units (one run, or one batch of runs) on a Dask cluster, one task each.

    Args:
        address: ``local:N`` (start a LocalCluster of N workers) or a scheduler address.
        timeout: Seconds per run, counted from submission (the driver keeps no more
            units in flight than the cluster has threads; a batch's limit is this
            times its runs); None for no limit.
    """

    def __init__(self, address: str, timeout: float | None = None) -> None:
        try:
            import dask
            import distributed
        except ImportError:
            raise ExecutorError(
                "--scheduler needs dask.distributed: pip install 'anat-mj[dask]'"
            ) from None

        self._distributed = distributed
        self.timeout = timeout
        self._cluster = None
        if address.startswith("local"):
            n = self._local_workers(address)
            with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
                self._cluster = distributed.LocalCluster(
                    n_workers=n,
                    threads_per_worker=1,
                    processes=True,
                    dashboard_address=None,
                    silence_logs=logging.ERROR,
                )
            self._client = distributed.Client(self._cluster)
        else:
            try:
                self._client = distributed.Client(address, timeout=30)
            except (OSError, TimeoutError) as exc:
                raise ExecutorError(f"--scheduler {address}: cannot connect: {exc}") from None
        self.capacity = max(1, sum(self._client.nthreads().values()))
        self._futures: dict[Any, tuple[Unit, float]] = {}

    @staticmethod
    def _local_workers(address: str) -> int:
        _, _, count = address.partition(":")
        if not count:
            return default_jobs()
        if not count.isdigit() or int(count) < 1:
            raise ExecutorError(f"--scheduler {address}: expected local:N with N >= 1")
        return int(count)

    def submit(self, unit: Unit) -> None:
        kind = "run" if len(unit_tasks(unit)) == 1 else "batch"
        key = f"anat-mj-{kind}-{unit.run_id}-{unit.attempt}"
        future = self._client.submit(run_unit, unit, key=key, pure=False, retries=0)
        self._futures[future] = (unit, time.monotonic())

    def _outcome(self, future: Any, unit: Unit) -> list[Outcome]:
        tasks = unit_tasks(unit)
        if future.status == "finished":
            rows = future.result()
            return [Outcome(t, "done", row=r) for t, r in zip(tasks, rows, strict=True)]
        exc = future.exception()
        if isinstance(exc, self._distributed.KilledWorker):
            return unit_outcomes(unit, "crashed", f"worker lost: {exc}")
        return [Outcome(t, "done", row={**error_row(exc), "wall_time": None}) for t in tasks]

    def poll(self, timeout: float) -> list[Outcome]:
        if not self._futures:
            time.sleep(min(timeout, 0.05))
            return []
        try:
            done, _ = self._distributed.wait(
                list(self._futures), timeout=timeout, return_when="FIRST_COMPLETED"
            )
        except TimeoutError:
            done = set()
        out = [o for f in done for o in self._outcome(f, self._futures.pop(f)[0])]
        if self.timeout is not None:
            now = time.monotonic()
            for future, (unit, since) in list(self._futures.items()):
                limit = unit_timeout(self.timeout, unit)
                if limit is not None and now - since >= limit:
                    future.cancel()
                    del self._futures[future]
                    out.extend(unit_outcomes(unit, "timeout", timed_out_message(limit, unit)))
        return out

    def close(self) -> None:
        for future in self._futures:
            future.cancel()
        self._futures.clear()
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    abort = close
