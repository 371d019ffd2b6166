"""``anat-mj sweep --batch N``: runs grouped into lockstep batches give the rows of
``--batch 1`` exactly (every metric, every kept time series); batches never mix
control periods or robots; a scenario that fails to parse, a stage that raises inside
the batch, a crashed worker and a timed-out batch all end in one row per run."""

from __future__ import annotations

import json
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from anat_mj.cli.sweep import main
from anat_mj.sweeps.driver import (
    SweepOptions,
    control_period,
    group_batches,
    run_sweep,
    structure_key,
)
from anat_mj.sweeps.executors import LocalPool
from anat_mj.sweeps.results import read_journal
from anat_mj.sweeps.spec import RunPoint, SweepError, expand, parse_sweep
from anat_mj.sweeps.validate import validate_points
from anat_mj.sweeps.worker import BatchTask, RunTask, execute, execute_batch

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "scenarios" / "examples"
THESIS = REPO / "scenarios" / "thesis"
SHORT = {
    "duration": 1.5,
    "faults[0].onset": 0.6,
    "fdi.detector.startup": 0.2,
    "output.settling_time": 0.2,
    "output.rerun": False,
}
#: Row columns that are clock readings, not results.
CLOCK = {"wall_time"}
#: summary.json keys that are clock readings.
SUMMARY_CLOCK = {"wall_time", "realtime_factor"}


def make(data: dict) -> tuple:
    sweep = parse_sweep(data, "batch.yaml", REPO)
    points, _ = expand(sweep)
    validate_points(points, sweep.source)
    return sweep, points


def thesis_like() -> tuple:
    """Four thesis reproductions (HGO/DOS sensor, STW-UIO actuator, STW-TOSM + STW-SOSM
    FTC actuator, GOS sensor), cut to 1.5 s, two seeds each."""
    return make(
        {
            "name": "thesis_like",
            "base": [
                str(THESIS / "ch3_hgo_sensor_q2.yaml"),
                str(THESIS / "ch3_stw_uio_actuator_q3.yaml"),
                str(THESIS / "ch4_ftc_stw_sosm_ftc_q3.yaml"),
                str(THESIS / "ch4_gos_sensor_q4.yaml"),
            ],
            "set": SHORT,
            "seeds": 2,
        }
    )


def mixed() -> tuple:
    """Sensor, actuator and component faults of several types, joints, magnitudes,
    seeds, controller gains and durations, side by side in one batch."""
    kp = [2000.0, 5.8, 5.8, 5.8, 5.8]
    return make(
        {
            "name": "mixed",
            "base": str(EXAMPLES / "sensor_bias.yaml"),
            "set": {**without(SHORT, {"duration"}), "output.baseline": False},
            "zip": {
                "faults[0].target": ["sensor", "actuator", "sensor", "actuator", "component"],
                "faults[0].type": ["bias", "bias", "noise", "loss_of_effectiveness", "payload"],
                "faults[0].joint": ["q3", "q2", "q4", "q2", "q5"],
                "faults[0].magnitude": [0.05, 3.0, 0.01, 0.5, 2.0],
                "controller.kp": [kp, [2000.0, 8.0, 8.0, 5.8, 5.8], kp, [2400.0, *kp[1:]], kp],
                "seed": [2, 5, 9, 11, 3],
                "duration": [1.5, 1.2, 1.5, 1.0, 1.3],
            },
        }
    )


class Recording(LocalPool):
    """A local pool that remembers the size of every unit submitted to it."""

    def __init__(self, jobs: int = 2, **kw):
        super().__init__(jobs, **kw)
        self.sizes: list[int] = []

    def submit(self, unit):
        self.sizes.append(len(unit.tasks) if isinstance(unit, BatchTask) else 1)
        super().submit(unit)


def options(out: Path, **kw) -> SweepOptions:
    kw.setdefault("jobs", 2)
    return SweepOptions(out=out, progress=False, **kw)


def table(out: Path) -> list[dict]:
    return pq.read_table(out / "results.parquet").to_pylist()


def without(row: dict, keys: set[str]) -> dict:
    return {k: v for k, v in row.items() if k not in keys}


def assert_same_sweep(a: Path, b: Path, points: list[RunPoint]) -> None:
    """Rows in point order, every column but wall_time exactly equal, and the
    detections and isolations of the kept runs equal."""
    rows_a, rows_b = table(a), table(b)
    assert [r["run_id"] for r in rows_a] == [p.run_id for p in points]
    assert [r["run_id"] for r in rows_b] == [p.run_id for p in points]
    assert all(r["status"] == "ok" for r in rows_a), [r["error"] for r in rows_a]
    assert list(rows_a[0]) == list(rows_b[0])  # the same columns, in the same order
    for ra, rb in zip(rows_a, rows_b, strict=True):
        assert without(ra, CLOCK) == without(rb, CLOCK), ra["run_id"]


def assert_same_runs(a: Path, b: Path, points: list[RunPoint]) -> None:
    """Each kept run's timeseries.parquet (every column) and summary.json (but its
    clock figures) equal, detections and isolations included."""
    for point in points:
        ta = pq.read_table(a / "runs" / point.run_id / "timeseries.parquet")
        tb = pq.read_table(b / "runs" / point.run_id / "timeseries.parquet")
        assert ta.column_names == tb.column_names
        for name in ta.column_names:
            assert ta.column(name).equals(tb.column(name)), (point.run_id, name)
        sa = json.loads((a / "runs" / point.run_id / "summary.json").read_text())
        sb = json.loads((b / "runs" / point.run_id / "summary.json").read_text())
        assert sa["detections"] == sb["detections"] and sa["isolations"] == sb["isolations"]
        assert without(sa, SUMMARY_CLOCK) == without(sb, SUMMARY_CLOCK)


def test_thesis_like_sweep_batch_4_equals_batch_1(tmp_path):
    sweep, points = thesis_like()
    solo, batched = Recording(), Recording()
    run_sweep(sweep, points, options(tmp_path / "b1", batch=1), executor=solo)
    report = run_sweep(sweep, points, options(tmp_path / "b4", batch=4), executor=batched)
    assert solo.sizes == [1] * 8 and batched.sizes == [4, 4]
    assert report.ok == len(points) == 8 and report.retried == 0
    assert_same_sweep(tmp_path / "b1", tmp_path / "b4", points)
    rows = table(tmp_path / "b4")
    assert any(r["fault0.detected"] for r in rows)  # the comparison covers detections
    # the journal holds every run once, whichever order the batches finished in
    assert len((tmp_path / "b4" / "results.jsonl").read_text().splitlines()) == len(points)


def test_mixed_sweep_batch_4_equals_batch_1_kept_runs_included(tmp_path):
    sweep, points = mixed()
    assert len({structure_key(p.scenario) for p in points}) == 1  # one structure
    batched = Recording()
    run_sweep(sweep, points, options(tmp_path / "b1", batch=1, keep_runs="all"))
    run_sweep(sweep, points, options(tmp_path / "b4", batch=4, keep_runs="all"), batched)
    assert batched.sizes == [3, 2]  # --batch 4, lowered so that both workers get a batch
    assert_same_sweep(tmp_path / "b1", tmp_path / "b4", points)
    assert_same_runs(tmp_path / "b1", tmp_path / "b4", points)
    rows = table(tmp_path / "b4")
    assert [r["fault0.type"] for r in rows] == [
        "bias",
        "bias",
        "noise",
        "loss_of_effectiveness",
        "payload",
    ]
    assert [r["steps"] for r in rows] == [1500, 1200, 1500, 1000, 1300]
    assert rows[0]["fault0.detected"]  # the sensor bias is found inside the batch
    assert all(r["attempts"] == 1 and r["wall_time"] > 0 for r in rows)


@pytest.mark.slow
def test_batches_on_a_dask_local_cluster_equal_batch_1(tmp_path):
    pytest.importorskip("distributed")
    sweep, points = mixed()
    run_sweep(sweep, points, options(tmp_path / "b1", batch=1))
    run_sweep(sweep, points, options(tmp_path / "dask", batch=4, scheduler="local:2"))
    assert_same_sweep(tmp_path / "b1", tmp_path / "dask", points)


def point(index: int, **scenario) -> RunPoint:
    return RunPoint(run_id=f"r{index}", index=index, values={}, scenario=scenario, seed=0)


def test_grouping_never_mixes_control_periods_or_robots():
    points = [
        point(0),  # the defaults: 1 ms, anat5
        point(1, timestep=0.002),
        point(2, robot={"model": "anat5"}),  # the default robot, spelled out
        point(3, timestep=0.001, control_period=0.002),  # 2 ms, like 1
        point(4, robot={"model": "anat7"}),
        point(5, control_period=0.001),
        point(6, timestep=0.002),
        point(7),
    ]
    batches = [[p.run_id for p in b] for b in group_batches(points, 3)]
    assert batches == [["r0", "r2", "r5"], ["r1", "r3", "r6"], ["r4"], ["r7"]]
    for batch in group_batches(points, 3):
        assert len({control_period(p.scenario) for p in batch}) == 1
        assert len({structure_key(p.scenario) for p in batch}) == 1
    assert [[p.run_id for p in b] for b in group_batches(points, 1)] == [[p.run_id] for p in points]
    assert len(group_batches(points, 100)) == 3
    with pytest.raises(SweepError, match="--batch"):
        group_batches(points, 0)


def test_control_period_is_the_schemas():
    """The key's period is what the parsed Scenario steps at (its defaults
    included), so the driver never ships run_batch a batch it refuses."""
    from anat_mj.config.scenario import read_yaml
    from anat_mj.loop.validate import parse_scenario

    base = read_yaml(EXAMPLES / "fault_free.yaml")
    for changes in ({}, {"timestep": 0.002}, {"control_period": 0.004}, {"timestep": 0.0005}):
        data = {**base, **changes}
        scenario = parse_scenario(dict(data), "fault_free.yaml", base_dir=EXAMPLES)
        assert control_period(data) == round(scenario.timestep * scenario.substeps, 12)


def test_a_sweep_over_the_timestep_batches_each_period_apart(tmp_path):
    sweep, points = make(
        {
            "name": "periods",
            "base": str(EXAMPLES / "fault_free.yaml"),
            "set": {"duration": 0.2},
            "grid": {"timestep": [0.001, 0.002], "seed": [1, 2, 3]},
        }
    )
    batches = group_batches(points, 4)
    assert [len(b) for b in batches] == [3, 3]
    assert [{p.scenario["timestep"] for p in b} for b in batches] == [{0.001}, {0.002}]
    report = run_sweep(sweep, points, options(tmp_path / "out", batch=4, jobs=1))
    assert report.ok == 6


def tasks_of(points: list[RunPoint], tmp_path: Path, keep: str = "none") -> list[RunTask]:
    return [
        RunTask(p.run_id, p.scenario, f"batch.yaml: {p.label()}", str(tmp_path), keep=keep)
        for p in points
    ]


def test_a_scenario_that_fails_to_parse_is_its_own_error_row(tmp_path):
    _, points = mixed()
    tasks = tasks_of(points[:3], tmp_path / "runs", keep="failed")
    broken = RunTask(
        "broken",
        {**points[1].scenario, "timestep": "soon"},
        "batch.yaml: run broken",
        tasks[0].runs_dir,
        keep="failed",
    )
    rows = execute_batch(BatchTask((tasks[0], broken, tasks[1], tasks[2])))
    assert [r["status"] for r in rows] == ["ok", "error", "ok", "ok"]
    assert "timestep" in rows[1]["error"] and rows[1]["metrics"] == {}
    assert (tmp_path / "runs" / "broken" / "error.txt").exists()  # keep=failed
    assert not (tmp_path / "runs" / points[0].run_id).exists()
    alone = [execute(t) for t in tasks]
    assert [r["metrics"] for r in rows if r["status"] == "ok"] == [r["metrics"] for r in alone]


def test_a_stage_bug_inside_the_batch_falls_back_to_runs_one_by_one(tmp_path, capfd):
    """The raising run's exception ends run_batch for every world; each run is then
    run alone, so the bug gets one error row with its traceback and the rest are ok."""
    _, points = make(
        {
            "name": "bug",
            "base": str(EXAMPLES / "sensor_bias.yaml"),
            "set": {**SHORT, "duration": 0.5, "faults[0].onset": 0.3},
            "zip": {
                "controller.type": ["pd", "test_sweep_helpers:RaisingController", "pd"],
                "seed": [1, 2, 3],
            },
        }
    )
    tasks = tasks_of(points, tmp_path / "runs", keep="failed")
    rows = execute_batch(BatchTask(tuple(tasks)))
    assert [r["status"] for r in rows] == ["ok", "error", "ok"]
    assert "a stage bug" in rows[1]["error"]
    assert "RaisingController" in (tmp_path / "runs" / points[1].run_id / "error.txt").read_text()
    assert "running its 3 runs one by one" in capfd.readouterr().err
    assert [r["metrics"] for r in rows] == [execute(t)["metrics"] for t in tasks]


def crash_sweep() -> tuple:
    return make(
        {
            "name": "crash",
            "base": str(EXAMPLES / "sensor_bias.yaml"),
            "set": {**SHORT, "duration": 0.5, "faults[0].onset": 0.25},
            "zip": {
                "controller.type": ["test_sweep_helpers:CrashController"] * 4,
                "faults[0].joint": ["q2", "q3", "q4", "q5"],
                "controller.crash_tag": [None, "once", None, "always"],
                "controller.crash_always": [False, False, False, True],
            },
        }
    )


def test_a_crashed_batch_is_retried_run_by_run(tmp_path, monkeypatch):
    """One batch of four; the worker dies building it. Each run is retried alone: the
    once-crashing run is ok on attempt 2, the always-crashing one is recorded crashed,
    and the innocent runs are ok; no row is lost or duplicated."""
    monkeypatch.setenv("ANAT_SWEEP_CRASH_DIR", str(tmp_path))
    sweep, points = crash_sweep()
    report = run_sweep(sweep, points, options(tmp_path / "out", batch=4))
    rows = table(tmp_path / "out")
    assert [r["run_id"] for r in rows] == [p.run_id for p in points]
    status = [(r["status"], r["attempts"]) for r in rows]
    assert status == [("ok", 2), ("ok", 2), ("ok", 2), ("crashed", 2)]
    assert "SIGKILL" in rows[3]["error"]
    assert report.retried == 4 and report.ok == 3 and report.failed == 1
    assert len(read_journal(tmp_path / "out" / "results.jsonl")) == 4
    assert len((tmp_path / "out" / "results.jsonl").read_text().splitlines()) == 4


def test_a_timed_out_batch_is_retried_run_by_run(tmp_path):
    """A batch's limit is the timeout times its runs: 3 × 4 s here. A sleepy run
    holds the batch past it; alone on the retry, it times out on its own and the
    others are ok."""
    sweep, points = make(
        {
            "name": "sleepy",
            "base": str(EXAMPLES / "sensor_bias.yaml"),
            "set": {
                **SHORT,
                "duration": 0.3,
                "faults[0].onset": 0.2,
                "fdi.detector.startup": 0.1,
                "output.settling_time": 0.1,
                "controller.type": "test_sweep_helpers:SleepyController",
            },
            "zip": {"controller.sleep": [0.0, 30.0, 0.0], "seed": [1, 2, 3]},
        }
    )
    # 4 s leaves a quick run its time alone on the retry on a loaded 2-core machine
    # (1.5 s did not, in CI); the sleeper's 30 s still passes 3 × 4 s and 4 s
    report = run_sweep(sweep, points, options(tmp_path / "out", batch=3, timeout=4.0, jobs=1))
    rows = table(tmp_path / "out")
    assert [(r["status"], r["attempts"]) for r in rows] == [("ok", 2), ("timeout", 2), ("ok", 2)]
    assert rows[1]["error"] == "timed out after 4.0 s"
    assert report.retried == 3


def test_ctrl_c_then_resume_with_batches(tmp_path):
    """Interrupted after its first batch, the sweep keeps those rows; --resume runs
    only the rest, in batches again, and the table is complete and in point order."""
    from test_sweep_exec import InterruptAfter

    sweep, points = make(
        {
            "name": "resume",
            "base": str(EXAMPLES / "sensor_bias.yaml"),
            "set": {**SHORT, "duration": 0.4, "faults[0].onset": 0.3},
            "grid": {"faults[0].joint": ["q2", "q3"], "seed": [1, 2, 3]},
        }
    )
    out = tmp_path / "out"
    report = run_sweep(sweep, points, options(out, batch=4), executor=InterruptAfter(1, 1))
    assert report.interrupted
    first = table(out)
    assert [r["run_id"] for r in first] == [p.run_id for p in points[:4]]
    report = run_sweep(sweep, points, options(out, batch=4, resume=True))
    assert report.skipped == 4 and report.ok == 2
    rows = table(out)
    assert [r["run_id"] for r in rows] == [p.run_id for p in points]
    assert all(r["status"] == "ok" and r["attempts"] == 1 for r in rows)
    assert len(read_journal(out / "results.jsonl")) == len(points)


def test_batch_below_1_is_refused_naming_the_flag(tmp_path, capsys):
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(
        json.dumps({"base": str(EXAMPLES / "fault_free.yaml"), "set": {"duration": 0.1}})
    )
    for value in ("0", "-3"):
        with pytest.raises(SystemExit) as exit_info:
            main(["sweep", str(sweep_file), "--out", str(tmp_path / "out"), "--batch", value])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert "--batch" in err and f"got {value}" in err
    assert not (tmp_path / "out").exists()
    with pytest.raises(SweepError, match=r"--batch: expected an integer >= 1, got 0"):
        SweepOptions(out=tmp_path / "o", batch=0)


def test_cli_batch_default_is_the_drivers_and_is_passed_on(tmp_path, monkeypatch):
    from anat_mj.cli import sweep as cli
    from anat_mj.sweeps import driver

    assert cli.DEFAULT_BATCH == driver.DEFAULT_BATCH == SweepOptions(out=tmp_path).batch == 32
    seen = []
    monkeypatch.setattr(
        driver, "run_sweep", lambda s, p, o: seen.append(o.batch) or driver.SweepReport(0, 0)
    )
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(
        json.dumps({"base": str(EXAMPLES / "fault_free.yaml"), "set": {"duration": 0.1}})
    )
    for extra, expected in (([], 32), (["--batch", "1"], 1)):
        out = tmp_path / f"out{expected}"
        assert main(["sweep", str(sweep_file), "--out", str(out), "--no-progress", *extra]) == 0
        assert seen[-1] == expected


def test_the_batch_size_leaves_no_worker_idle():
    """--batch is lowered so that the runs still make one batch per worker."""
    from anat_mj.sweeps.driver import batch_size

    assert batch_size(8, 64, 2) == 8
    assert batch_size(8, 5, 2) == 3
    assert batch_size(8, 1, 4) == 1
    assert batch_size(1, 100, 1) == 1
