"""The Dask executor: the same tasks and outcomes as :class:`LocalPool`, on a
distributed cluster (``--scheduler tcp://host:8786``) or a LocalCluster started here
(``--scheduler local:N``: N worker processes of one thread each).

Crash handling. When a worker process dies, the scheduler reschedules its tasks up to
``distributed.scheduler.allowed-failures`` times before failing them with
KilledWorker. The LocalCluster started here sets it to 0, so the driver's own
retry-once rule applies exactly as for the local pool; on an external cluster the
cluster's setting applies first, then the driver retries once more.

Timeouts. A Dask task cannot be stopped once running; a run past its timeout is
recorded as ``timeout`` and its future cancelled, but its worker thread runs on.
"""

from __future__ import annotations

import logging
import time
from typing import Any

from anat_mj.sweep.executors import ExecutorError, Outcome
from anat_mj.sweep.worker import RunTask, execute


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError:
        raise ExecutorError(
            "--scheduler needs dask.distributed: pip install 'anat-mj[dask]'"
        ) from None
    return distributed


class DaskPool:
    """Runs tasks on a Dask cluster.

    Args:
        address: ``local:N`` (start a LocalCluster of N workers) or a scheduler address.
        timeout: Seconds per run, counted from submission (the driver keeps no more
            runs in flight than the cluster has threads); None for no limit.
    """

    def __init__(self, address: str, timeout: float | None = None) -> None:
        distributed = _import_distributed()
        import dask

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
        threads = sum(self._client.nthreads().values())
        self.capacity = max(1, threads)
        self._futures: dict[Any, tuple[RunTask, float]] = {}

    @staticmethod
    def _local_workers(address: str) -> int:
        from anat_mj.sweep.executors import default_jobs

        _, _, count = address.partition(":")
        if not count:
            return default_jobs()
        if not count.isdigit() or int(count) < 1:
            raise ExecutorError(f"--scheduler {address}: expected local:N with N >= 1")
        return int(count)

    def submit(self, task: RunTask) -> None:
        key = f"anat-mj-run-{task.run_id}-{task.attempt}"
        future = self._client.submit(execute, task, key=key, pure=False, retries=0)
        self._futures[future] = (task, time.monotonic())

    def _outcome(self, future: Any, task: RunTask) -> Outcome:
        if future.status == "finished":
            return Outcome(task, "done", row=future.result())
        exc = future.exception()
        if isinstance(exc, self._distributed.KilledWorker):
            return Outcome(task, "crashed", error=f"worker lost: {exc}")
        row = {
            "status": "error",
            "error": f"{type(exc).__name__}: {exc}",
            "metrics": {},
            "wall_time": None,
        }
        return Outcome(task, "done", row=row)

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
        out = [self._outcome(f, self._futures.pop(f)[0]) for f in done]
        if self.timeout is not None:
            now = time.monotonic()
            for future, (task, since) in list(self._futures.items()):
                if now - since >= self.timeout:
                    future.cancel()
                    del self._futures[future]
                    out.append(Outcome(task, "timeout", error=f"timed out after {self.timeout} s"))
        return out

    def close(self) -> None:
        for future in self._futures:
            future.cancel()
        self._futures.clear()
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()

    abort = close
