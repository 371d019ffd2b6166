"""Executing sweeps: determinism across executors, crash retry, timeout, Ctrl-C and
--resume, results.parquet, the CLI and the report."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from anat_mj.cli.sweep import main
from anat_mj.sweeps.driver import SweepOptions, run_sweep
from anat_mj.sweeps.executors import LocalPool
from anat_mj.sweeps.results import read_journal
from anat_mj.sweeps.spec import expand, parse_sweep
from anat_mj.sweeps.validate import validate_points

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "scenarios" / "examples"
SHORT = {
    "duration": 0.5,
    "faults[0].onset": 0.25,
    "fdi.detector.startup": 0.1,
    "output.settling_time": 0.1,
}
NOT_METRICS = {"wall_time"}


def small_sweep(**data):
    data.setdefault("base", str(EXAMPLES / "sensor_bias.yaml"))
    data["set"] = {**SHORT, **data.get("set", {})}
    data.setdefault("grid", {"faults[0].joint": ["q2", "q3"], "faults[0].magnitude": [0.02, 0.1]})
    sweep = parse_sweep(data, "small.yaml", REPO)
    points, _ = expand(sweep)
    validate_points(points, sweep.source)
    return sweep, points


def table(out: Path) -> list[dict]:
    return pq.read_table(out / "results.parquet").to_pylist()


def comparable(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in NOT_METRICS} for r in rows]


def options(out: Path, **kw) -> SweepOptions:
    # the per-run path (crash attribution, timeouts, Ctrl-C counts); batches of
    # several runs are tests/test_sweep_batch.py's
    kw.setdefault("batch", 1)
    return SweepOptions(out=out, progress=False, **kw)


def test_identical_metrics_for_j1_j2(tmp_path):
    sweep, points = small_sweep()
    run_sweep(sweep, points, options(tmp_path / "j1", jobs=1))
    run_sweep(sweep, points, options(tmp_path / "j2", jobs=2))
    a, b = table(tmp_path / "j1"), table(tmp_path / "j2")
    assert [r["run_id"] for r in a] == [p.run_id for p in points]
    assert all(r["status"] == "ok" for r in a)
    assert {"fault0.detection_delay", "false_alarms", "tracking_rmse.q2"} <= set(a[0])
    assert a[0]["fault0.id"] == "bias_q3"
    assert comparable(a) == comparable(b)


@pytest.mark.slow
def test_identical_metrics_on_dask_local_cluster(tmp_path):
    pytest.importorskip("distributed")
    sweep, points = small_sweep()
    run_sweep(sweep, points, options(tmp_path / "j1", jobs=1))
    run_sweep(sweep, points, options(tmp_path / "dask", scheduler="local:2"))
    assert comparable(table(tmp_path / "j1")) == comparable(table(tmp_path / "dask"))


def crash_sweep():
    helper = "test_sweep_helpers:CrashController"
    return small_sweep(
        set={"controller.type": helper},
        grid={},
        zip={
            "faults[0].joint": ["q2", "q3", "q4", "q5"],
            "controller.crash_tag": [None, "once", None, "always"],
            "controller.crash_always": [False, False, False, True],
        },
    )


def test_killed_worker_is_retried_once_no_row_lost_or_duplicated(tmp_path, monkeypatch):
    monkeypatch.setenv("ANAT_SWEEP_CRASH_DIR", str(tmp_path))
    sweep, points = crash_sweep()
    report = run_sweep(sweep, points, options(tmp_path / "out", jobs=2))
    rows = table(tmp_path / "out")
    assert [r["run_id"] for r in rows] == [p.run_id for p in points]
    status = {r["controller.crash_tag"]: (r["status"], r["attempts"]) for r in rows}
    assert status["once"] == ("ok", 2)  # killed on its first attempt, fine on the retry
    assert status["always"] == ("crashed", 2)
    assert "SIGKILL" in next(r["error"] for r in rows if r["status"] == "crashed")
    assert [r["status"] for r in rows if r["controller.crash_tag"] is None] == ["ok", "ok"]
    journal = (tmp_path / "out" / "results.jsonl").read_text().splitlines()
    assert len(journal) == 4 and report.retried == 2 and report.failed == 1


def test_timeout_records_the_run_and_goes_on(tmp_path):
    sweep, points = small_sweep(
        set={"controller.type": "test_sweep_helpers:SleepyController"},
        grid={"controller.sleep": [0.0, 30.0]},
    )
    # the limit must leave the quick run its time on a loaded 2-core machine (1.5 s did
    # not, beside the suite's other worker): the sleeper's 30 s still passes it
    run_sweep(sweep, points, options(tmp_path / "out", jobs=2, timeout=6.0))
    rows = table(tmp_path / "out")
    assert [r["status"] for r in rows] == ["ok", "timeout"]
    assert "timed out" in rows[1]["error"]


class InterruptAfter(LocalPool):
    """A local pool whose poll raises KeyboardInterrupt once ``n`` runs finished."""

    def __init__(self, n: int, jobs: int):
        super().__init__(jobs)
        self.n = n

    def poll(self, timeout):
        if self.n <= 0:
            raise KeyboardInterrupt
        out = super().poll(timeout)
        self.n -= len(out)
        return out


def test_ctrl_c_keeps_finished_rows_and_resume_runs_only_missing(tmp_path):
    sweep, points = small_sweep()
    out = tmp_path / "out"
    report = run_sweep(sweep, points, options(out), executor=InterruptAfter(2, jobs=1))
    assert report.interrupted
    first = table(out)  # a complete, readable table of the finished rows
    assert 2 <= len(first) < len(points) and all(r["status"] == "ok" for r in first)
    with (out / "results.jsonl").open("a") as f:
        f.write('{"run_id": "torn')  # a crash mid-write: the torn line is ignored
    with pytest.raises(Exception, match="--resume"):
        run_sweep(sweep, points, options(out))
    report = run_sweep(sweep, points, options(out, resume=True, jobs=2))
    assert report.skipped == len(first) and report.ok == len(points) - len(first)
    rows = table(out)
    assert [r["run_id"] for r in rows] == [p.run_id for p in points]
    before = {r["run_id"]: r["wall_time"] for r in first}
    assert all(r["wall_time"] == before[r["run_id"]] for r in rows if r["run_id"] in before)
    assert len(read_journal(out / "results.jsonl")) == len(points)


def test_cli_sweep_keep_runs_and_report(tmp_path, capsys):
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(
        json.dumps(
            {
                "base": str(EXAMPLES / "sensor_bias.yaml"),
                "set": {**SHORT, "fdi.detector.calibration": None, "fdi.detector.threshold": 0.01},
                "grid": {"faults[0].joint": ["q2", "q3"], "fdi.detector.threshold": [0.005, 0.05]},
            }
        )
    )
    out = tmp_path / "out"
    args = ["sweep", str(sweep_file), "--out", str(out), "-j", "2", "--keep-runs", "all"]
    assert main([*args, "--no-progress"]) == 0
    captured = capsys.readouterr()
    assert "detection_rate" in captured.out and "isolated as" in captured.out
    assert len(list((out / "runs").iterdir())) == 4
    assert (next((out / "runs").iterdir()) / "summary.json").exists()
    assert main(["report", str(out)]) == 0
    report = out / "report"
    assert {"report.md", "confusion.png", "detection_vs_magnitude.png", "roc.png"} <= {
        p.name for p in report.iterdir()
    }
    assert "Isolation confusion matrix" in (report / "report.md").read_text()
    assert main(["sweep", str(sweep_file), "--out", str(out), "--group-by", "nope"]) == 2
    assert len(read_journal(out / "results.jsonl")) == 4  # refused before any run


def test_workers_start_with_one_thread_numeric_pools_user_values_kept(tmp_path, monkeypatch):
    """-j N workers must not each start an N-thread BLAS pool (N² threads on N
    cores); a value the user set wins, and the driver's own environment is unchanged."""
    import multiprocessing as mp
    import os

    from anat_mj.sweeps.executors import _single_threaded_numerics

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    seen = tmp_path / "env.txt"
    command = f'echo "$OPENBLAS_NUM_THREADS $OMP_NUM_THREADS" > {seen}'
    child = mp.get_context("spawn").Process(target=os.system, args=(command,))
    with _single_threaded_numerics():
        child.start()
    child.join(60)
    assert seen.read_text().split() == ["1", "3"]
    assert "OPENBLAS_NUM_THREADS" not in os.environ and os.environ["OMP_NUM_THREADS"] == "3"


def test_the_table_is_written_when_the_first_row_comes(tmp_path):
    """The first row rewrites results.parquet at once (then every flush_every), so the
    table is there to read from the first finished run on."""
    from anat_mj.sweeps.results import ResultsStore

    store = ResultsStore(tmp_path, ["a", "b"], ["run_id"], flush_every=3600.0)
    store.append({"run_id": "b", "status": "ok", "x": 1.0})
    assert table(tmp_path) == [{"run_id": "b", "status": "ok", "x": 1.0}]
    store.append({"run_id": "a", "status": "ok", "x": 2.0})
    assert len(table(tmp_path)) == 1  # the next rewrite waits for flush_every
    store.close()
    assert [r["run_id"] for r in table(tmp_path)] == ["a", "b"]


def test_a_worker_imports_neither_the_driver_nor_pyarrow():
    """What a spawned worker imports to run units (anat_mj.sweeps.executors, the parser,
    the runners): the sweep package names its driver lazily, and the run files import
    pyarrow only to write, so a worker that keeps no run starts without them."""
    import subprocess
    import sys

    code = (
        "import sys, anat_mj.sweeps.executors, anat_mj.config.scenario, anat_mj.loop.batch, "
        "anat_mj.loop.runner; print(sorted(m for m in ('pyarrow', 'pandas', "
        "'anat_mj.sweeps.driver', 'anat_mj.sweeps.results') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    import anat_mj.sweeps as package

    assert package.run_sweep is run_sweep and "run_sweep" in dir(package)


def test_a_worker_told_to_stop_exits_at_once_with_status_0():
    """A stopped worker ends through os._exit (no interpreter teardown on the sweep's
    clock) with exit code 0, which the pool does not count as a death."""
    pool = LocalPool(1)
    worker = pool._spawn()
    worker.conn.send(None)
    worker.process.join(30)
    assert worker.process.exitcode == 0
    pool.abort()


class InProcess:
    """An executor that runs each unit in this process at its first poll, and logs
    the driver's calls (``submit``) beside the store's (``append``)."""

    capacity = 1

    def __init__(self, log: list[str]):
        self.log, self.units = log, []

    def submit(self, unit):
        self.log.append(f"submit {unit.run_id}")
        self.units.append(unit)

    def poll(self, timeout):
        from anat_mj.sweeps.executors import Outcome
        from anat_mj.sweeps.worker import run_unit, unit_tasks

        out = []
        while self.units:
            unit = self.units.pop(0)
            rows = run_unit(unit)
            out += [Outcome(t, "done", row=r) for t, r in zip(unit_tasks(unit), rows, strict=True)]
        return out

    def close(self):
        pass

    def abort(self):
        pass


def test_the_next_unit_goes_out_before_the_finished_rows_are_written(tmp_path, monkeypatch):
    """A worker must not wait while the driver journals rows and rewrites the table:
    the driver refills every free worker first."""
    from anat_mj.sweeps import results

    sweep, points = small_sweep()
    log: list[str] = []
    original = results.ResultsStore.append

    def append(self, row):
        log.append(f"append {row['run_id']}")
        original(self, row)

    monkeypatch.setattr(results.ResultsStore, "append", append)
    report = run_sweep(sweep, points[:3], options(tmp_path / "out"), executor=InProcess(log))
    assert report.ok == 3
    ids = [p.run_id for p in points[:3]]
    assert log == [
        f"submit {ids[0]}",
        f"submit {ids[1]}",
        f"append {ids[0]}",
        f"submit {ids[2]}",
        f"append {ids[1]}",
        f"append {ids[2]}",
    ]
