"""Fault triggers on MuJoCo runs: a start or stop on a condition or an event
(anat_mj/faults/triggers.py, anat_mj/loop/triggers.py, docs/faults.md "Triggers").

Each firing is checked against the recorded signal it watches: the first tick at which
the condition has held for its time, the onset one control period later, the fault's
profile column rising at that row and not before.
"""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pyarrow as pa
import pytest
import yaml
from rerun.chunk import RrdReader

import anat_mj
from anat_mj.errors import ScenarioError
from anat_mj.loop.summary import NOT_TRIGGERED
from anat_mj.loop.triggers import point_to_geom_distance
from anat_mj.sweeps.summary import fault_records

ROOT = Path(__file__).resolve().parents[1]
THESIS = ROOT / "scenarios" / "thesis"
TASK = ROOT / "scenarios" / "task"
DT = 1e-3


def momentum_run(faults: list[dict], duration: float = 4.0, **extra) -> dict:
    """The ch3 momentum scenario (its calibration holds) with these faults."""
    data = yaml.safe_load((THESIS / "ch3_momentum_actuator_q3.yaml").read_text())
    data["fdi"]["detector"]["calibration"] = str(THESIS / data["fdi"]["detector"]["calibration"])
    data.update(duration=duration, faults=faults, **extra)
    return data


MOTOR = {"id": "motor_q3", "target": "actuator", "joint": "q3", "type": "bias", "magnitude": 2.0}
CONDITION = {"signal": "q.q3", "above": 0.15, "for": 0.05}


def first_held(t: np.ndarray, holds: np.ndarray, hold: float) -> int:
    """The first row k at which ``holds`` has been true at every row since some row
    s with t[k] − t[s] >= hold (the definition in docs/faults.md)."""
    since = None
    for k, ok in enumerate(holds):
        since = (k if since is None else since) if ok else None
        if since is not None and t[k] - t[since] >= hold - 1e-9:
            return k
    raise AssertionError("the condition never held")


def rising_row(column: np.ndarray) -> int:
    rows = np.flatnonzero(np.asarray(column) > 0)
    assert rows.size, "the fault never became active"
    return int(rows[0])


#: A condition-started fault, a cascade 0.2 s after it, and one that never fires.
CASCADE = [
    {**MOTOR, "start": CONDITION},
    {"id": "neighbour_q2", "target": "actuator", "joint": "q2", "type": "bias",
     "magnitude": 1.0, "start": {"event": "onset", "fault": "motor_q3", "delay": 0.2}},
    {"id": "never", "target": "sensor", "joint": "q4", "type": "bias", "magnitude": 0.1,
     "start": {"signal": "q.q4", "above": 5.0}},
]  # fmt: skip


@pytest.fixture(scope="module")
def cascade():
    return anat_mj.run(momentum_run(copy.deepcopy(CASCADE)))


def test_a_condition_fires_at_the_first_tick_it_has_held_for_its_time(cascade):
    c, faults = cascade.columns, cascade.summary["faults"]
    k = first_held(c["t"], c["q.q3"] > 0.15, 0.05)
    motor = faults[0]
    assert motor["trigger"]["start"] == {
        "when": "q.q3 > 0.15 for 0.05 s",
        "status": "triggered",
        "fired_at": c["t"][k],
    }
    assert motor["onset"] == c["t"][k + 1]
    # the fault is in the plant from the next tick on, not before
    assert rising_row(c["fault.motor_q3"]) == k + 1
    assert np.all(c["fault.motor_q3"][k + 1 :] == 1.0)
    # the applied torque of the step at the onset carries the bias, the one before not
    dtau = c["tau_act.q3"] - c["tau_cmd.q3"]
    assert abs(dtau[k]) < 1e-9 and dtau[k + 1] == pytest.approx(2.0, abs=1e-9)


def test_a_cascade_starts_at_the_first_onset_plus_its_delay_to_the_tick(cascade):
    c, (motor, neighbour, _) = cascade.columns, cascade.summary["faults"]
    assert neighbour["onset"] == pytest.approx(motor["onset"] + 0.2, abs=1e-12)
    assert neighbour["trigger"]["start"]["fired_at"] == motor["onset"]
    row = rising_row(c["fault.neighbour_q2"])
    assert c["t"][row] == pytest.approx(motor["onset"] + 0.2, abs=1e-9)
    assert row == rising_row(c["fault.motor_q3"]) + 200  # 0.2 s of 1 ms ticks


def test_a_trigger_that_never_fires_is_reported_and_counts_as_no_fault(cascade):
    summary, c = cascade.summary, cascade.columns
    never = summary["faults"][2]
    assert never["onset"] is None
    assert never["trigger"]["start"]["status"] == "not triggered"
    assert summary["metrics"]["never"] == NOT_TRIGGERED
    assert not np.any(c["fault.never"])
    assert np.all(c["q.q4"] <= 5.0)  # the condition indeed never held
    # the run with the fault left out gives the same figures
    without = anat_mj.run(momentum_run(copy.deepcopy(CASCADE[:2])))
    for key in ("false_alarms", "tracking_rmse_post_fault", "false_alarm_rate"):
        assert summary[key] == without.summary[key]
    assert summary["metrics"]["motor_q3"] == without.summary["metrics"]["motor_q3"]
    # a sweep's per-fault records leave it out
    row = {"status": "ok"} | {f"never.{k}": v for k, v in NOT_TRIGGERED.items()}
    assert fault_records([row]) == []


def test_a_triggered_fault_is_the_fault_at_its_actual_onset_bit_for_bit(cascade):
    """The onset a trigger gives is the whole of its effect: the run equals the one
    with those onsets written as times, column for column."""
    motor, neighbour, _ = cascade.summary["faults"]
    timed = [
        {**MOTOR, "onset": motor["onset"]},
        {"id": "neighbour_q2", "target": "actuator", "joint": "q2", "type": "bias",
         "magnitude": 1.0, "onset": neighbour["onset"]},
    ]  # fmt: skip
    other = anat_mj.run(momentum_run(timed))
    for key, values in other.columns.items():
        np.testing.assert_array_equal(cascade.columns[key], values, err_msg=key)
    assert other.summary["metrics"] == {
        k: v for k, v in cascade.summary["metrics"].items() if k != "never"
    }


def test_an_isolation_event_starts_a_fault_the_tick_after_the_isolation():
    faults = [
        {**MOTOR, "onset": 1.5},
        {"id": "after_iso", "target": "sensor", "joint": "q5", "type": "bias",
         "magnitude": 0.05, "start": {"event": "isolation", "target": "actuator",
                                      "joint": "q3", "delay": 0.1}},
    ]  # fmt: skip
    run = anat_mj.run(momentum_run(faults, duration=3.0))
    iso = next(e for e in run.summary["isolations"] if e["joint"] == "q3")
    fault = run.summary["faults"][1]
    assert fault["trigger"]["start"]["fired_at"] == iso["time"]
    assert fault["onset"] == pytest.approx(iso["time"] + DT + 0.1, abs=1e-12)
    t = run.columns["t"]
    assert t[rising_row(run.columns["fault.after_iso"])] == pytest.approx(fault["onset"], abs=1e-9)


def test_a_stop_condition_ends_the_fault_and_a_stop_on_its_own_onset_gives_a_duration():
    faults = [
        {**MOTOR, "onset": 1.0, "stop": {"signal": "t", "above": 1.2995}},
        {"id": "pulse_q2", "target": "actuator", "joint": "q2", "type": "bias",
         "magnitude": 1.0, "start": {"signal": "q.q5", "above": 0.1},
         "stop": {"event": "onset", "fault": "pulse_q2", "delay": 0.25}},
    ]  # fmt: skip
    run = anat_mj.run(momentum_run(faults, duration=3.0))
    c, (timed, pulse) = run.columns, run.summary["faults"]
    k = int(np.flatnonzero(c["t"] > 1.2995)[0])
    assert timed["end"] == c["t"][k + 1]
    assert np.flatnonzero(c["fault.motor_q3"] > 0)[-1] == k  # on through row k, off after
    on = np.flatnonzero(c["fault.pulse_q2"] > 0)
    assert pulse["end"] == pytest.approx(pulse["onset"] + 0.25, abs=1e-12)
    assert on.size == 250 and np.all(np.diff(on) == 1)
    assert c["t"][on[0]] == pulse["onset"]


def test_point_to_geom_distance_is_analytic_for_spheres_and_rotated_boxes():
    sphere = int(mujoco.mjtGeom.mjGEOM_SPHERE)
    box = int(mujoco.mjtGeom.mjGEOM_BOX)
    eye = np.eye(3).ravel()
    assert point_to_geom_distance([1, 2, 2], sphere, [0.5, 0, 0], np.zeros(3), eye) == 2.5
    # a box turned 90° about z: its 0.3 half-size now lies along world y
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).ravel()
    half = np.array([0.1, 0.3, 0.2])
    assert point_to_geom_distance([0, 0.5, 0], box, half, np.zeros(3), rot) == pytest.approx(0.4)
    assert point_to_geom_distance([0.5, 0, 0], box, half, np.zeros(3), rot) == pytest.approx(0.2)
    corner = point_to_geom_distance([0.6, 0.4, 0], box, half, np.zeros(3), rot)
    assert corner == pytest.approx(math.hypot(0.3, 0.3))
    assert point_to_geom_distance([0, 0, 0.1], box, half, np.zeros(3), rot) == pytest.approx(-0.1)


def test_an_obstacle_event_fires_when_the_recorded_tool_comes_within_its_distance():
    data = yaml.safe_load((TASK / "triangle_obstacle.yaml").read_text())
    data["duration"] = 4.0
    post = data["scene"]["obstacles"][0]
    center, radius = np.array(post["center"]), post["radius"]
    fault = {"id": "near", "target": "actuator", "joint": "q4", "type": "bias",
             "magnitude": 0.5, "start": {"event": "obstacle", "within": 0.0}}  # fmt: skip
    probe = anat_mj.run({**data, "faults": [fault]})
    c = probe.columns
    tool = np.stack([c[f"tool.{a}"] for a in "xyz"], axis=1)
    distance = np.linalg.norm(tool - center, axis=1) - radius
    within = float(np.quantile(distance, 0.3))  # a distance the tool does reach
    fault["start"] = {"event": "obstacle", "within": within, "obstacle": "post"}
    run = anat_mj.run({**data, "faults": [fault]})
    k = int(np.flatnonzero(distance <= within)[0])
    near = run.summary["faults"][0]
    assert near["trigger"]["start"]["fired_at"] == c["t"][k]
    assert near["onset"] == c["t"][k + 1]
    np.testing.assert_array_equal(run.columns["tool.x"][: k + 2], c["tool.x"][: k + 2])


def test_a_brake_event_starts_a_fault_after_the_brake():
    data = yaml.safe_load((TASK / "triangle_float_q3.yaml").read_text())
    cal = data["fdi"]["detector"]["calibration"]
    data["fdi"]["detector"]["calibration"] = str(TASK / cal)
    data["duration"] = 4.5
    data["faults"][0]["onset"] = 3.0
    data["faults"].append(
        {"id": "after_brake", "target": "sensor", "joint": "q5", "type": "bias",
         "magnitude": 0.01, "start": {"event": "brake", "joint": "q3"}}
    )  # fmt: skip
    run = anat_mj.run(data)
    (brake,) = run.summary["brakes"]
    fault = run.summary["faults"][1]
    assert fault["trigger"]["start"]["fired_at"] == brake["time"]
    assert fault["onset"] == pytest.approx(brake["time"] + DT, abs=1e-12)


def test_the_recording_shows_the_trigger_firing(cascade, tmp_path):
    run_dir = cascade.save(tmp_path / "run", record=True)
    texts, times = [], []
    for chunk in RrdReader(run_dir / "run.rrd").stream().to_chunks():
        if chunk.entity_path != "/events/faults" or chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        times += list(rb.column("sim_time").cast(pa.int64()).to_numpy() * 1e-9)
        texts += [v[0] for v in rb.column("TextLog:text").to_pylist()]
    fired = [(t, s) for t, s in zip(times, texts, strict=True) if "start trigger fired" in s]
    motor = cascade.summary["faults"][0]
    assert any(
        "motor_q3" in s and "q.q3 > 0.15 for 0.05 s" in s and t == pytest.approx(f, abs=1e-6)
        for t, s in fired
        for f in [motor["trigger"]["start"]["fired_at"]]
    )
    assert not any("never" in s for _, s in fired)


# ---------------------------------------------------------------- bad input
BAD = [
    ({**MOTOR, "onset": 1.0, "start": CONDITION}, "faults[0].start", "either onset or start"),
    ({**MOTOR}, "faults[0].onset", "or a 'start' trigger"),
    ({**MOTOR, "start": {"signal": "q.q9", "above": 1}}, "faults[0].start.signal", "q.q9"),
    ({**MOTOR, "start": {"signal": "tau_act.q3", "above": 1}}, "faults[0].start.signal",
     "force over the next step"),
    ({**MOTOR, "start": {"signal": "velocity.q3", "above": 1}}, "faults[0].start.signal",
     "expected one of"),
    ({**MOTOR, "start": {"signal": "q.q3"}}, "faults[0].start", "exactly one of 'above'"),
    ({**MOTOR, "start": {"signal": "q.q3", "above": 1, "for": -1}}, "faults[0].start.for",
     "greater than or equal"),
    ({**MOTOR, "start": {"event": "onset", "fault": "ghost"}}, "faults[0].start.fault",
     "no fault has id 'ghost'"),
    ({**MOTOR, "start": {"event": "wormhole"}}, "faults[0].start", "expected a condition"),
    ({**MOTOR, "start": {"event": "brake", "joint": "q3"}}, "faults[0].start.event",
     "only in tool_path runs"),
    ({**MOTOR, "start": {"event": "obstacle", "within": 0.1}}, "faults[0].start.event",
     "scene.obstacles"),
    ({**MOTOR, "start": {"signal": "tool.x", "above": 0.1}}, "faults[0].start.signal",
     "tool_path runs"),
    ({**MOTOR, "onset": 1.0, "stop": {"event": "onset", "fault": "motor_q3"}, "end": 2.0},
     "faults[0].stop", "either end or stop"),
]  # fmt: skip


@pytest.mark.parametrize(("fault", "path", "text"), BAD)
def test_bad_triggers_are_refused_with_the_key_path(fault, path, text):
    with pytest.raises(ScenarioError) as err:
        anat_mj.load(momentum_run([fault]))
    assert f": {path}: " in str(err.value) and text in str(err.value)


def test_a_cycle_among_cascades_is_refused_with_the_cycle():
    faults = [
        {**MOTOR, "start": {"event": "onset", "fault": "b"}},
        {"id": "b", "target": "actuator", "joint": "q2", "type": "bias", "magnitude": 1.0,
         "start": {"signal": "fault.c", "above": 0.5}},
        {"id": "c", "target": "actuator", "joint": "q4", "type": "bias", "magnitude": 1.0,
         "start": {"event": "onset", "fault": "motor_q3", "delay": 0.1}},
    ]  # fmt: skip
    with pytest.raises(
        ScenarioError, match=r"faults\[0\]\.start: .*motor_q3 -> b -> c -> motor_q3"
    ):
        anat_mj.load(momentum_run(faults))


def test_a_condition_on_a_residual_the_run_lacks_is_refused_when_the_banks_are_known():
    fault = {**MOTOR, "start": {"signal": "residual.momentum.tau9", "above": 1.0}}
    with pytest.raises(ScenarioError, match=r"faults\[0\]\.start\.signal: .*momentum\.tau3"):
        anat_mj.run(momentum_run([fault]))


def test_the_cli_exits_2_naming_the_key_path(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(
        yaml.safe_dump(momentum_run([{**MOTOR, "start": {"event": "onset", "fault": "ghost"}}]))
    )
    proc = subprocess.run(
        [sys.executable, "-m", "anat_mj.cli", "run", str(path), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2
    assert f"{path}: faults[0].start.fault: no fault has id 'ghost'" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_the_documented_cascade_example_runs_as_docs_faults_md_says():
    run = anat_mj.run(ROOT / "scenarios" / "examples" / "cascade.yaml", record=False)
    c, (motor, overload) = run.columns, run.summary["faults"]
    k = first_held(c["t"], c["q.q3"] > 0.15, 0.05)
    assert motor["onset"] == c["t"][k + 1]
    on = np.flatnonzero(c["fault.overload_q2"] > 0)
    assert c["t"][on[0]] == pytest.approx(motor["onset"] + 0.2, abs=1e-9)
    assert on.size == 1000 and overload["end"] == pytest.approx(overload["onset"] + 1.0)


def test_worlds_of_a_lockstep_batch_trigger_as_they_do_alone():
    """Four worlds, each with its own threshold (one never reached), stepped together
    (the SineStack path too), give each world's lone run bit for bit."""
    from anat_mj.loop.batch import run_batch
    from anat_mj.loop.runner import run_scenario

    scenarios = []
    for above in (0.1, 0.15, 0.19, 0.5):
        faults = copy.deepcopy(CASCADE[:2])
        faults[0]["start"]["above"] = above
        scenarios.append(anat_mj.load(momentum_run(faults, duration=2.5)))
    batch = run_batch(scenarios, [0, 0, 0, 0])
    for scenario, together in zip(scenarios, batch, strict=True):
        alone = run_scenario(scenario, seed=0)
        assert together.summary["faults"] == alone.summary["faults"]
        for key, values in alone.columns.items():
            np.testing.assert_array_equal(together.columns[key], values, err_msg=key)
    assert batch[3].summary["faults"][0]["onset"] is None  # q3 never reaches 0.5 rad
    assert batch[3].summary["faults"][1]["onset"] is None  # so its cascade never starts
