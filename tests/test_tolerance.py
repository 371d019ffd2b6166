"""Fault tolerance on MuJoCo data (docs/fault-tolerance.md): the supervisor's sensor
correction against the same seed with ``response: none`` and fault-free, the
identification of bias and scale from the reading's jump, the refusal for a stuck
sensor, and the guard undoing a response that does not clear its residuals."""

from __future__ import annotations

import copy
import re
from pathlib import Path

import numpy as np
import pytest

from anat_mj.config.scenario import read_yaml
from anat_mj.ftc.identify import identify_sensor_fault
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import load_scenario, parse_scenario
from anat_mj.record.metrics import fault_metrics

EXAMPLES = Path(__file__).resolve().parents[1] / "scenarios" / "examples"


def _first_response(summary: dict) -> dict:
    """The supervisor's first response to an isolation (the feedback hold's events,
    which come earlier, aside)."""
    skip = ("feedback", "identification deferred")
    return next(e for e in summary["responses"] if not e["action"].startswith(skip))


def _example(**fault) -> dict:
    data = read_yaml(EXAMPLES / "sensor_bias.yaml")
    data["faults"][0].update(fault)
    data["output"] = {"rerun": False}
    return data


def _run(data: dict, response: str | None = None, faults: bool = True, seed: int = 5):
    data = copy.deepcopy(data)
    if response is not None:
        data["supervisor"] = {"response": response}
    if not faults:
        data["faults"] = []
    return run_scenario(parse_scenario(data, "test", base_dir=EXAMPLES), seed=seed)


def _post_rmse(result, joint: str, onset: float) -> float:
    c = result.columns
    keep = c["t"] >= onset
    return float(np.sqrt(np.mean((c[f"qref.{joint}"][keep] - c[f"q.{joint}"][keep]) ** 2)))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("joint", "kind", "magnitude"),
    [
        ("q4", "bias", 0.03),
        ("q4", "scale", 0.3),
    ],
)
def test_sensor_correction_against_no_response_and_fault_free(joint, kind, magnitude):
    """Joints, magnitudes and a seed the example was not made with: the corrected run
    tracks within 1.5× the fault-free run; a bias correction is never worse than no
    response (a scale raises a weak PD's loop gain, so no response may track better
    than fault-free: the bound against it is the fault-free one, docs). Where the
    slopes tell bias and scale apart, the identified one is the fault; where they do
    not (q4 at 4.2 s), the weighted correction still explains the jump."""
    onset = 5.3 if kind == "scale" else 4.2  # a scale needs the joint away from 0 and moving
    data = _example(joint=joint, type=kind, magnitude=magnitude, onset=onset, id="f")
    auto, none, free = _run(data), _run(data, "none"), _run(data, faults=False)
    rmse = {
        k: _post_rmse(r, joint, onset) for k, r in (("auto", auto), ("none", none), ("free", free))
    }
    assert rmse["auto"] <= 1.5 * rmse["free"], rmse
    if kind == "bias":
        assert rmse["auto"] <= rmse["none"], rmse
    first = _first_response(auto.summary)
    assert first["joint"] == joint and first["identified"] == "offset"
    if "not told apart" in first["action"]:
        q0 = float(np.interp(onset, auto.columns["t"], auto.columns[f"q.{joint}"]))
        jump = magnitude if kind == "bias" else magnitude * q0
        assert abs(first["offset"] + (first["gain"] - 1.0) * q0 - jump) < 2e-3, first
    elif kind == "bias":
        assert abs(first["offset"] - magnitude) < 2e-3 and first["gain"] == 1.0
    else:
        assert abs(first["gain"] - (1 + magnitude)) < 0.02 and first["offset"] == 0.0
    # response: none detects the same fault and does nothing
    assert none.summary["metrics"]["f"]["isolation_correct"]
    assert all(r["action"].startswith("none") for r in none.summary["responses"])


@pytest.mark.slow
@pytest.mark.parametrize(
    ("joint", "kind", "magnitude", "onset", "seed"),
    [
        ("q3", "scale", -0.1324, 6.794, 319),  # --random 30 --rng 5
        ("q3", "scale", -0.1561, 6.731, 453),  # --rng 1
        ("q5", "scale", 0.3961, 3.964, 187),  # --rng 5
    ],
)
def test_velocities_fed_during_a_hold_follow_the_arm(joint, kind, magnitude, onset, seed):
    """Random variants (not tuned on) that the hold failed while it froze every
    joint's velocity at its value before the jump: the damping terms then acted on a
    stale velocity, kicked the arm and bent the readings the identification fits
    (1.07×, 1.13× and 2.86× none before; docs/fault-tolerance.md). With the
    velocities integrated by the nominal model under the applied torque, each
    corrected run is no worse than no response and within 1.5× the fault-free run,
    measured here on the same seed."""
    data = _example(joint=joint, type=kind, magnitude=magnitude, onset=onset, id="f")
    auto, none = _run(data, seed=seed), _run(data, "none", seed=seed)
    free = _run(data, faults=False, seed=seed)
    actions = [e["action"] for e in auto.summary["responses"]]
    assert any(a.startswith("feedback held") for a in actions), actions
    rmse = {
        k: _post_rmse(r, joint, onset) for k, r in (("auto", auto), ("none", none), ("free", free))
    }
    assert rmse["auto"] <= rmse["none"] and rmse["auto"] <= 1.5 * rmse["free"], rmse


@pytest.mark.slow
def test_a_scale_under_computed_torque_is_not_read_as_a_bias():
    """Computed torque (scenarios/tolerance/), scale +0.3 on q4 at 5.6 s, seed 11.
    When "told apart" meant two predicted slopes 3 standard errors apart, judged by
    the closer, this scale was read as a bias with full confidence (1.44× none, 45×
    fault-free: computed torque's wandering velocity moved the fitted slope). Told apart
    at odds beyond 99 : 1, it is identified as the scale within 1 %, and the run is no
    worse than none and within 1.5× fault-free, measured here."""
    path = EXAMPLES.parent / "tolerance" / "sensor_bias_computed_torque.yaml"
    data = read_yaml(path)
    data["faults"][0].update(joint="q4", type="scale", magnitude=0.3, onset=5.6, id="f")
    data["output"] = {"rerun": False}

    def run(mode: str, faults: bool = True):
        d = copy.deepcopy(data)
        d["supervisor"] = {"response": mode}
        if not faults:
            d["faults"] = []
        return run_scenario(parse_scenario(d, "ct", base_dir=path.parent), seed=11)

    auto, none, free = run("auto"), run("none"), run("auto", faults=False)
    first = _first_response(auto.summary)
    assert "corrected as a scale" in first["action"], first
    assert abs(first["gain"] - 1.3) < 0.013, first
    rmse = {
        k: _post_rmse(r, "q4", 5.6) for k, r in (("auto", auto), ("none", none), ("free", free))
    }
    assert rmse["auto"] <= rmse["none"] and rmse["auto"] <= 1.5 * rmse["free"], rmse


def test_a_corrected_bias_leaves_no_damping_kick():
    """The correction moves the observers onto the identified reading and velocity
    *now*, not a shift of their state: they had absorbed only part of the jump, and
    shifting that lag left a reversed jump in their innovation that wound up the
    velocity estimate and kicked the PD's damping (0.0245 rad, 1.15× fault-free,
    before; 0.0218 after). Seed 2, q5, bias 0.05 at 5 s, measured against fault-free
    in the same test."""
    data = _example(joint="q5", type="bias", magnitude=0.05, onset=5.0, id="f")
    auto, free = _run(data, seed=2), _run(data, faults=False, seed=2)
    ratio = _post_rmse(auto, "q5", 5.0) / _post_rmse(free, "q5", 5.0)
    assert ratio <= 1.05, ratio


@pytest.mark.slow
@pytest.mark.parametrize(
    ("joint", "magnitude", "onset", "seed"),
    [("q5", 0.2304, 6.848, 285), ("q4", -0.1277, 4.783, 640)],
)
def test_an_ambiguous_scale_on_a_slow_joint_is_told_apart(joint, magnitude, onset, seed):
    """Two scale faults of the random variants (``--random 30 --rng 5``, not tuned
    on) whose joint was too slow at the onset for the slopes to tell bias from scale
    by 3 standard errors at isolation. Taken as a bias (three versions ago) the
    corrected run was 2.29× and 1.35× fault-free, 1.94× and 1.03× none. With the
    feedback held across the jump (velocities integrated by the nominal model), the
    identification tells the scale apart at odds beyond 99 : 1, at isolation or after
    waiting for more readings (deferred): the gain is the fault's within 1 %, the run
    not worse than none and within 1.5× fault-free, all measured here."""
    data = _example(joint=joint, type="scale", magnitude=magnitude, onset=onset, id="f")
    auto, none = _run(data, seed=seed), _run(data, "none", seed=seed)
    free = _run(data, faults=False, seed=seed)
    actions = [e["action"] for e in auto.summary["responses"]]
    assert any(a.startswith("feedback held") for a in actions), actions
    first = _first_response(auto.summary)
    assert "corrected as a scale" in first["action"], first
    assert "not told apart" not in first["action"], first
    assert abs(first["gain"] - (1.0 + magnitude)) < 0.01 * (1.0 + magnitude), first
    rmse = {
        k: _post_rmse(r, joint, onset) for k, r in (("auto", auto), ("none", none), ("free", free))
    }
    assert rmse["auto"] <= rmse["none"] and rmse["auto"] <= 1.5 * rmse["free"], rmse


def test_identification_weighs_bias_and_scale_on_a_slow_joint():
    """A scale of 1.3 at a turning point (velocity 0 at the onset): the slopes cannot
    tell it from a bias, so the estimate is weighed between them, and either way the
    corrected reading is continuous at the jump; on a moving joint the same scale is
    resolved."""
    rng = np.random.default_rng(1)
    t = np.arange(150) * 1e-3
    q = 0.3 - 0.4 * (t - 0.12) ** 2  # at rest at the onset (t = 0.12 s)
    y = q + rng.normal(0, 1e-4, t.size)
    y[120:] *= 1.3
    est = identify_sensor_fault(y, 1e-3, noise_floor=1e-4)
    assert est.kind == "offset" and not est.gain_resolved
    assert 0.0 < est.p_scale < 1.0 and 1.0 < est.gain < 1.3
    assert abs(est.offset + (est.gain - 1.0) * 0.3 - 0.09) < 1e-3  # g·q0 + c = 1.3·q0


def test_identification_of_bias_scale_and_stuck_from_a_reading():
    """A synthetic reading of a moving joint with encoder noise: each fault type is
    identified with its parameter (bias c, scale g) from the jump alone."""
    rng = np.random.default_rng(0)
    t = np.arange(150) * 1e-3
    q = 0.2 + 0.5 * t - 0.5 * t**2  # a smooth joint motion [rad], 0.38 rad/s at the onset
    noise = rng.normal(0, 1e-4, t.size)
    onset = 120
    bias = q + noise
    bias[onset:] += 0.03
    est = identify_sensor_fault(bias, 1e-3, noise_floor=1e-4)
    assert est.kind == "offset" and est.jump_index == onset and abs(est.offset - 0.03) < 5e-4
    scale = q + noise
    scale[onset:] *= 1.5
    est = identify_sensor_fault(scale, 1e-3, noise_floor=1e-4)
    assert est.kind == "offset" and abs(est.gain - 1.5) < 0.01 and est.offset == 0.0
    stuck = q + noise
    stuck[onset:] = stuck[onset]
    assert identify_sensor_fault(stuck, 1e-3, noise_floor=1e-4).kind == "frozen"
    garbage = q + noise
    garbage[onset:] = rng.uniform(-1, 1, t.size - onset)
    assert identify_sensor_fault(garbage, 1e-3, noise_floor=1e-4).kind == "erratic"
    assert identify_sensor_fault(q + noise, 1e-3, noise_floor=1e-4).kind == "none"
    spiked = bias.copy()
    spiked[60] += 8e-4  # one 8σ reading well before the onset: a spike, not the jump
    est = identify_sensor_fault(spiked, 1e-3, noise_floor=1e-4)
    assert est.kind == "offset" and est.jump_index == onset and abs(est.offset - 0.03) < 5e-4


def test_stuck_sensor_response_is_refused_and_logged():
    data = _example(type="stuck", magnitude=None, id="f")
    data["faults"][0].pop("magnitude")
    auto = _run(data, seed=2)
    response = _first_response(auto.summary)
    assert response["identified"] == "frozen" and "refused" in response["action"]
    assert auto.summary["metrics"]["f"]["isolation_correct"]
    assert bool(np.all(auto.columns["qhat.q3"] == auto.columns["y.q3"]))  # nothing switched


def test_guard_undoes_a_correction_that_does_not_clear_its_residuals():
    """A bias that toggles every 40 ms (intermittent, period 80 ms) changes faster
    than identification can follow: its residuals keep firing, each episode asks for a
    new correction, and the third within guard_time undoes the correction (the raw
    reading again, as with response: none), for the rest of the run."""
    data = _example(profile="intermittent", period=0.08, duty=0.5, id="f")
    auto, none = _run(data, seed=2), _run(data, "none", seed=2)
    undone = [r for r in auto.summary["responses"] if r["action"].startswith("guard")]
    assert len(undone) == 1, auto.summary["responses"]
    t_undo = undone[0]["time"]
    assert 5.0 < t_undo <= 5.0 + 0.5
    c = auto.columns
    after = c["t"] > t_undo + 1e-9
    assert np.array_equal(c["qhat.q3"][after], c["y.q3"][after])
    post = auto.summary["tracking_rmse_post_fault"]["q3"]
    assert post <= 1.05 * none.summary["tracking_rmse_post_fault"]["q3"]


def test_a_guard_undoes_a_correction_whose_residuals_come_back():
    """The guard's rule on the supervisor alone: a 0.05 bias on a moving q2 is
    isolated and corrected at 0.52 s; its residuals fire again from 0.85 s, in the
    second half of the 0.5 s guard window, so at 1.02 s the correction is undone."""
    from anat_mj.ftc.supervisor import BankInfo, Supervisor
    from anat_mj.stages import Decision

    n, dt = 2, 1e-3
    sup = Supervisor(("q1", "q2"), dt, np.full(n, 1e-4), guard_time=0.5)
    sup.reset([BankInfo("b", "sensor", np.eye(n, dtype=bool))], lambda *a: None)
    rng = np.random.default_rng(0)
    out = np.zeros(n)
    quiet, firing = np.zeros(n, bool), np.array([False, True])
    for k in range(1500):
        t = k * dt
        y = np.array([0.0, 0.3 * t + (0.05 if t >= 0.5 else 0.0)]) + rng.normal(0, 1e-4, n)
        sup.correct(y, out)
        isolating = k == 520
        alarms = firing if (isolating or t > 0.85) else quiet
        decision = Decision(alarms, ("sensor", "q2") if isolating else None, 0.05, isolating)
        sup.update(t, [decision], np.zeros(n), out)
    actions = [e["action"] for e in sup.events]
    assert actions[0].startswith("reading of q2 corrected") and actions[-1].startswith("guard")
    assert sup.offset[1] == 0.0 and sup.gain[1] == 1.0 and not sup.corrected[1]


def test_detection_is_credited_only_to_alarms_rising_after_the_fault():
    """An alarm still on from the first fault does not detect the second, and an
    alarm on a residual outside a fault's signature row does not detect it."""
    from anat_mj.faults import FaultSpec

    t = np.arange(1000) * 1e-3
    a1 = (t >= 0.2) & (t < 0.8)  # sensor residual of q1, on across the second onset
    a2 = t >= 0.9  # actuator residual of q2
    columns = {"t": t, "alarm.s.q1": a1, "alarm.m.tau2": a2}
    rows = {
        "s.q1": {"isolates": "sensor", "joints": ["q1"]},
        "m.tau2": {"isolates": "actuator", "joints": ["q2"]},
    }
    faults = [
        FaultSpec(id="a", target="sensor", joint="q1", type="bias", magnitude=0.1, onset=0.2),
        FaultSpec(id="b", target="actuator", joint="q2", type="bias", magnitude=1.0, onset=0.5),
        FaultSpec(id="c", target="sensor", joint="q2", type="bias", magnitude=0.1, onset=0.6),
    ]
    isolations = [
        {"time": 0.21, "target": "sensor", "joint": "q1"},
        {"time": 0.95, "target": "actuator", "joint": "q2"},
    ]
    m = fault_metrics(columns, faults, isolations, rows)
    assert m["a"]["detected"] and m["a"]["detection_delay"] == pytest.approx(0.0)
    assert m["b"]["detection_delay"] == pytest.approx(0.4)  # not the q1 alarm at 0.5 s
    assert m["b"]["isolation_correct"] and m["b"]["isolation_delay"] == pytest.approx(0.45)
    assert not m["c"]["detected"]  # no sensor residual of q2 rose


def test_calibrate_a_scenario_with_one_detector_per_bank(tmp_path):
    """``fdi.detector`` as a list (one per bank): calibrate writes one file with every
    bank's residuals, both detectors load it, and the run isolates with two banks."""
    from anat_mj.analysis.calibrate import calibrate
    from anat_mj.fdi import load_calibration
    from anat_mj.loop.validate import load_scenario

    data = read_yaml(EXAMPLES / "mixed_faults.yaml")
    data.update(duration=2.5, output={"rerun": False})
    data["faults"] = [data["faults"][1] | {"onset": 2.0}]  # the actuator fault only
    data["fdi"]["detector"] = [
        {"calibration": "two.calibration.json", "startup": 0.8},
        {"calibration": "two.calibration.json", "startup": 1.0},
    ]
    path = tmp_path / "two.yaml"
    import yaml

    path.write_text(yaml.safe_dump(data))
    written = calibrate(path, runs=4, target_false_alarm_rate=1e-3, margin=1.5, jobs=2)
    scenario = load_scenario(path)
    names = [f"stw_tosmo.gos.q{j}" for j in range(1, 6)] + [f"momentum.tau{j}" for j in range(1, 6)]
    assert load_calibration(written, names).shape == (10,)
    result = run_scenario(scenario, seed=3)
    assert result.summary["false_alarms"] == 0
    assert result.summary["metrics"][data["faults"][0]["id"]]["isolation_correct"]


@pytest.mark.slow
def test_mixed_sensor_and_actuator_faults_are_each_isolated_by_their_own_bank():
    """scenarios/examples/mixed_faults.yaml: a q3 encoder bias at 3 s and a q4 actuator
    bias at 6 s, a GOS STW-TOSM bank and a momentum bank. Each fault is detected by an
    alarm of its own signature row rising after its onset, and isolated correctly; the
    momentum residuals the reading's jump kicks trigger no actuator response; each
    response leaves its joint better than response: none on the same seed."""
    from anat_mj.loop.validate import load_scenario

    scenario = load_scenario(EXAMPLES / "mixed_faults.yaml")
    auto = run_scenario(scenario)
    none = run_scenario(
        scenario.model_copy(
            update={"supervisor": scenario.supervisor.model_copy(update={"response": "none"})}
        )
    )
    m = auto.summary["metrics"]
    assert auto.summary["false_alarms"] == 0
    assert m["sensor_q3"]["isolated_as"] == {"target": "sensor", "joint": "q3"}
    assert m["actuator_q4"]["isolated_as"] == {"target": "actuator", "joint": "q4"}
    assert 0 < m["sensor_q3"]["detection_delay"] < 0.05
    assert 0 < m["actuator_q4"]["detection_delay"] < 0.1
    # the actuator fault's detection is the first momentum.tau4 alarm rising after 6 s
    first_own = min(
        d["time"]
        for d in auto.summary["detections"]
        if d["residual"] == "momentum.tau4" and d["time"] >= 6.0
    )
    assert first_own == pytest.approx(6.0 + m["actuator_q4"]["detection_delay"])
    actions = [(r["target"], r["joint"], r["action"]) for r in auto.summary["responses"]]
    assert not any(
        t == "actuator" and not a.startswith("none") for t, j, a in actions if j != "q4"
    ), actions
    for joint in ("q3", "q4"):
        post = auto.summary["tracking_rmse_post_fault"][joint]
        assert post < none.summary["tracking_rmse_post_fault"][joint], joint


def test_bank_lists_are_validated_with_their_key_paths():
    base = read_yaml(EXAMPLES / "mixed_faults.yaml")
    cases = [
        (
            {
                "observer": [{"type": "stw_tosmo", "scheme": "gos"}] * 2,
                "detector": {"threshold": 1.0},
            },
            "fdi.observer[1]: residual 'stw_tosmo.gos.q1' is also a residual of fdi.observer[0]",
        ),
        (
            {"observer": [{"type": "momentum"}], "detector": [{"threshold": 1.0}] * 2},
            "one detector mapping, or a list of 1",
        ),
        ({"observer": [], "detector": {"threshold": 1.0}}, "non-empty list"),
    ]
    from anat_mj.errors import ScenarioError

    for fdi, message in cases:
        data = copy.deepcopy(base) | {"fdi": fdi}
        with pytest.raises(ScenarioError, match=re.escape(message)):
            parse_scenario(data, "mixed.yaml", base_dir=EXAMPLES)
    data = copy.deepcopy(base)
    data["controller"]["fhat_source"] = "stw_uio"
    data["fdi"]["detector"] = {"threshold": 1.0}
    with pytest.raises(ScenarioError, match=r"controller: fhat_source: expected the type of one"):
        parse_scenario(data, "mixed.yaml", base_dir=EXAMPLES)


def test_a_sensor_isolation_without_a_jump_takes_no_response():
    """The first wave's anat7 case: an intermittent actuator bias on q4 fires the GOS
    sensor bank, which isolates 'sensor q4'. The reading never jumped, so there is no
    sensor fault to correct: the supervisor logs that and does nothing, and the run is
    the response: none run (before, the wrong correction ended 1.5 rad off)."""
    kp, kd = [2000.0] + [5.8] * 6, [400.0] + [4.2] * 6
    data = {
        "name": "anat7_intermittent_actuator",
        "robot": {"model": "anat7"},
        "duration": 6.0,
        "seed": 1,
        "reference": {"type": "sine", "amplitude": {"q2": 0.3, "q4": 0.2}, "frequency": 0.2},
        "faults": [
            {
                "id": "f",
                "target": "actuator",
                "joint": "q4",
                "type": "bias",
                "magnitude": 2.0,
                "onset": 4.0,
                "profile": "intermittent",
                "period": 2.0,
                "duty": 0.5,
            }
        ],
        "fdi": {
            "observer": {"type": "stw_tosmo", "scheme": "gos"},
            "detector": {"threshold": 0.003, "startup": 1.0},
        },
        "controller": {"type": "pd", "kp": kp, "kd": kd},
        "output": {"rerun": False},
    }
    auto = run_scenario(parse_scenario(data, "anat7"))
    none = run_scenario(parse_scenario(data | {"supervisor": {"response": "none"}}, "anat7"))
    assert auto.summary["metrics"]["f"]["isolated_as"] == {"target": "sensor", "joint": "q4"}
    assert all("no jump" in r["action"] for r in auto.summary["responses"])
    assert np.array_equal(auto.columns["q.q4"], none.columns["q.q4"])


def test_metrics_do_not_credit_one_fault_with_anothers_alarms_or_isolation():
    """Review cases: a fault that ended is not detected by a later fault's alarm; an
    undetected fault does not take a later same-joint fault's detection or isolation;
    an isolation that names another fault is not a wrong isolation of this one."""
    from anat_mj.faults import FaultSpec

    t = np.arange(15000) * 1e-3
    off = np.zeros_like(t, bool)
    rows = {
        "g.q3": {"isolates": "sensor", "joints": ["q3"]},
        "g.q4": {"isolates": "sensor", "joints": ["q4"]},
        "m.tau4": {"isolates": "actuator", "joints": ["q4"]},
    }

    def fault(fid, target, joint, onset, **kw):
        return FaultSpec(id=fid, target=target, joint=joint, type="bias", magnitude=0.05,
                         onset=onset, **kw)  # fmt: skip

    cols = {"t": t, "alarm.g.q3": (t >= 10.02) & (t < 10.2), "alarm.g.q4": off, "alarm.m.tau4": off}
    faults = [fault("A", "sensor", "q3", 5.0, end=5.5), fault("B", "sensor", "q3", 10.0)]
    m = fault_metrics(cols, faults, [{"time": 10.03, "target": "sensor", "joint": "q3"}], rows)
    assert not m["A"]["detected"] and m["B"]["detection_delay"] == pytest.approx(0.02)
    cols = {"t": t, "alarm.g.q3": off, "alarm.g.q4": off, "alarm.m.tau4": t >= 10.05}
    faults = [fault("A", "actuator", "q4", 5.0), fault("B", "actuator", "q4", 10.0)]
    m = fault_metrics(cols, faults, [{"time": 10.1, "target": "actuator", "joint": "q4"}], rows)
    assert not m["A"]["detected"] and m["A"]["isolated_as"] is None
    assert m["B"]["isolation_correct"]
    cols = {"t": t, "alarm.g.q3": off, "alarm.g.q4": t >= 5.02, "alarm.m.tau4": off}
    faults = [fault("A", "sensor", "q3", 5.0), fault("B", "sensor", "q4", 5.0)]
    m = fault_metrics(cols, faults, [{"time": 5.03, "target": "sensor", "joint": "q4"}], rows)
    assert m["A"]["isolated_as"] is None and m["B"]["isolation_correct"]


@pytest.mark.slow
def test_two_sensor_banks_isolating_one_jump_on_the_same_tick():
    """Two DOS banks (HGO and exponential HGO, their thesis calibrations) isolate the
    same q4 bias at the same tick: the first corrects it, the second is told the jump
    is corrected already (it used to identify on a window of one reading and crash)."""
    from anat_mj.config.limits import VALIDATED

    thesis = EXAMPLES.parent / "thesis"
    a, b = (
        read_yaml(thesis / "ch3_hgo_sensor_q3.yaml"),
        read_yaml(thesis / "ch3_hgo_exp_sensor_q3.yaml"),
    )
    data = copy.deepcopy(a)
    data["fdi"] = {"observer": [a["fdi"]["observer"], b["fdi"]["observer"]],
                   "detector": [a["fdi"]["detector"], b["fdi"]["detector"]]}  # fmt: skip
    data.update(supervisor={"response": "auto"}, duration=16.0)
    data["faults"][0].update(joint="q4", magnitude=0.05, id="f")
    r = run_scenario(parse_scenario(data, "two", base_dir=thesis, checks=VALIDATED), seed=0)
    first = [i for i in r.summary["isolations"] if i["time"] == r.summary["isolations"][0]["time"]]
    assert {i["bank"] for i in first} == {"hgo.dos", "hgo_exp.dos"}
    skip = ("feedback", "identification deferred")
    actions = [e["action"] for e in r.summary["responses"] if not e["action"].startswith(skip)]
    assert actions[0].startswith("reading of q4 corrected") and "corrected already" in actions[1]


def test_a_second_fault_on_a_corrected_sensor_is_corrected_and_kept():
    """A 0.05 rad bias on q3 at 5 s, then 0.03 more at 5.35 s, inside the first
    correction's guard window: the second jump is identified and composed, and the
    first correction's guard does not undo both (it used to, leaving 0.08 rad in)."""
    data = _example(id="a", onset=5.0)
    data["faults"].append(
        {"id": "b", "target": "sensor", "joint": "q3", "type": "bias", "magnitude": 0.03,
         "onset": 5.35}
    )  # fmt: skip
    data["duration"] = 7.5
    r = _run(data, seed=2)
    assert not any(e["action"].startswith("guard") for e in r.summary["responses"])
    c = r.columns
    after = c["t"] >= 6.0
    assert np.max(np.abs(c["qhat.q3"][after] - c["q.q3"][after])) < 2e-3


def test_the_feedback_hold_fires_only_at_a_sensor_jump():
    """The hold's band (10·√6·σ of the reading's second difference, plus 1e4 rad/s²·dt²)
    is never crossed by noise and motion alone: fault-free runs of the example on five
    seeds hold nothing, and the mixed example holds q3 at its bias and nothing at the
    q4 actuator fault, whose accelerations are the largest measured."""
    data = _example()
    for seed in range(5):
        free = _run(data, faults=False, seed=seed)
        assert not [e for e in free.summary["responses"] if e["action"].startswith("feedback")]
    mixed = run_scenario(load_scenario(EXAMPLES / "mixed_faults.yaml"))
    held = [e for e in mixed.summary["responses"] if e["action"].startswith("feedback held")]
    assert [(e["joint"], e["time"]) for e in held] == [("q3", 3.0)]


def test_a_slope_that_fits_neither_hypothesis_is_not_told_apart():
    """A bias of +0.03 at a turning point whose slope also changes by 0.3 rad/s at
    the jump (a kick): neither bias (slope unchanged) nor scale (slope × g) predicts
    the slope after it, so decisive odds between the two would only say which misses
    less. The identification leaves it unresolved (weighed, and deferred by the
    supervisor while the feedback is held) instead of committing to one."""
    rng = np.random.default_rng(4)
    t = np.arange(150) * 1e-3
    onset = 0.09
    q = 0.3 + 0.3 * np.clip(t - onset, 0.0, None)  # at rest, then a kick of 0.3 rad/s
    y = q + 1e-4 * rng.standard_normal(t.size) + 0.03 * (t >= onset)
    est = identify_sensor_fault(y, 1e-3, noise_floor=1e-4)
    assert est.kind == "offset" and abs(est.jump - 0.03) < 2e-3, est
    assert not est.gain_resolved, est


def test_the_fed_velocities_during_a_hold_follow_the_nominal_model():
    """While a joint is held, the velocity fed to the controller is the last one moved
    on by one explicit Euler step of the nominal model's forward dynamics, from last
    tick's feedback under the last period's torque; a braked joint is fed 0. Without
    a model the velocity is held constant; a model without a torque is refused."""
    from anat_mj.ftc.jump_hold import JumpHold
    from anat_mj.loop.build import nominal_model

    scenario = load_scenario(EXAMPLES / "sensor_bias.yaml")
    nominal = nominal_model(scenario, np.random.default_rng(0))
    n, dt = nominal.n, 1e-3
    names = tuple(f"q{j + 1}" for j in range(n))
    with pytest.raises(ValueError, match="go together"):
        JumpHold(names, dt, np.full(n, 1e-4), nominal=nominal)
    tau, braked = np.array([150.0, 0.4, -0.2, 0.1, 0.05]), np.zeros(n, bool)
    braked[4] = True
    hold = JumpHold(names, dt, np.full(n, 1e-4), nominal=nominal, torque=tau, braked=braked)
    frozen = JumpHold(names, dt, np.full(n, 1e-4))
    ok, none = np.ones(n, bool), (np.zeros(n), np.ones(n))
    v = np.array([0.0, 0.1, -0.05, 0.02, 0.03])
    q_prev = np.array([0.5, 0.2, -0.1, 0.05, 0.0])
    for h in (hold, frozen):
        for k in range(3):  # three readings on a straight line: nothing held
            q = q_prev + v * dt * (k - 2)
            out = h.update(k * dt, q.copy(), q.copy(), v.copy(), ok, none, [])
        np.testing.assert_array_equal(out, v)
    y = q_prev + v * dt
    y[2] += 0.05  # q3's reading jumps
    events: list = []
    fed = hold.update(3 * dt, y.copy(), y.copy(), v + 1.0, ok, none, events)
    assert hold.held[2] and events and events[0]["action"].startswith("feedback held")
    want = v + dt * nominal.forward_acceleration(q_prev, v, tau)
    want[4] = 0.0
    np.testing.assert_allclose(fed, want, rtol=1e-12, atol=1e-15)
    assert abs(fed[2] - v[2]) > 0.0  # it moves: not the frozen velocity
    np.testing.assert_array_equal(
        frozen.update(3 * dt, y.copy(), y.copy(), v + 1.0, ok, none, []), v
    )
