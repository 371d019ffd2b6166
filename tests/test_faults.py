"""Every fault type under every profile shows exactly its effect from its onset step,
on MuJoCo data, against the formulas in docs/faults.md."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from test_fault_helpers import DT, anat5, beta_ref, run

from anat_mj.faults import MENU, FaultSpec

ONSET, END, STEPS = 0.05, 0.25, 300
PROFILES = {
    "abrupt": {},
    "incipient": {"rate": 20.0},
    "ramp": {"ramp_time": 0.1},
    "intermittent": {"period": 0.04, "duty": 0.5},
}
MAGNITUDE = {
    ("sensor", "bias"): 0.01,
    ("sensor", "scale"): 0.5,
    ("sensor", "constant"): 0.3,
    ("sensor", "noise"): 0.01,
    ("sensor", "delay"): 0.02,
    ("actuator", "loss_of_effectiveness"): 0.5,
    ("actuator", "bias"): 1.5,
    ("actuator", "saturation"): 1.0,
    ("component", "payload"): 2.0,
    ("component", "friction"): 0.5,
    ("component", "frictionloss"): 0.3,
}
JOINT = "q3"
J = 2
CASES = [(t, ty, p) for t, menu in MENU.items() for ty in menu for p in PROFILES]


def _spec(target: str, type_: str, profile: str) -> FaultSpec:
    return FaultSpec(
        target=target,
        joint=JOINT,
        type=type_,
        magnitude=MAGNITUDE.get((target, type_), 0.0),
        onset=ONSET,
        end=END,
        profile=profile,
        **PROFILES[profile],
    )


def _check_beta(spec: FaultSpec, t: np.ndarray, beta: np.ndarray) -> None:
    onset_k = round(ONSET / DT)
    assert np.all(beta[:onset_k] == 0.0) and np.all(beta[t >= END - 1e-9] == 0.0)
    if spec.profile != "intermittent":
        np.testing.assert_allclose(beta, beta_ref(spec, t), rtol=0, atol=1e-12)
        return
    assert set(np.unique(beta)) == {0.0, 1.0}
    assert beta[onset_k] == 1.0  # the first window opens at onset
    per_period = round(spec.period / DT)
    window = beta[onset_k : onset_k + 4 * per_period].reshape(4, per_period)
    assert np.all(window.sum(axis=1) == per_period * spec.duty)


def _expected_sensor(spec: FaultSpec, r, b: np.ndarray) -> np.ndarray | None:
    q, m = r.q[:, J], spec.magnitude
    if spec.type == "bias":
        return q + m * b
    if spec.type == "scale":
        return (1.0 + m * b) * q
    if spec.type == "constant":
        return (1.0 - b) * q + b * m
    if spec.type == "stuck":
        hold = q[round(ONSET / DT)]
        return np.where(b == 1.0, hold, (1.0 - b) * q + b * hold)
    if spec.type == "delay":
        k = np.arange(q.shape[0])
        lag = np.rint(m * b / DT).astype(int)
        return q[np.maximum(k - lag, 0)]
    return None


def _check_sensor(spec: FaultSpec, r) -> None:
    b = r.beta[:, 0]
    others = np.arange(5) != J
    np.testing.assert_array_equal(r.y[:, others], r.q[:, others])
    expected = _expected_sensor(spec, r, b)
    y, q = r.y[:, J], r.q[:, J]
    np.testing.assert_array_equal(y[b == 0.0], q[b == 0.0])
    if expected is not None:
        np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12)
    elif spec.type == "noise":
        on = b > 0.2
        assert np.all(y[on] != q[on])
        z = (y[on] - q[on]) / (spec.magnitude * b[on])
        assert 0.7 < z.std() < 1.3  # ~100 samples; the 3 % check is in test_plant
    else:  # garbage: uniform within the joint range, a fresh draw every step
        lo, hi = anat5().jnt_range[J]
        u = (y[b > 0] - (1.0 - b[b > 0]) * q[b > 0]) / b[b > 0]
        assert np.all((u >= lo - 1e-9) & (u <= hi + 1e-9))
        assert np.unique(np.round(u, 12)).size == u.size
        assert u.std() > 0.15 * (hi - lo)


def _check_actuator(spec: FaultSpec, r) -> None:
    # Row k's torque was applied over the step starting at t[k-1]: use β there.
    b, c, act = r.beta[:-1, 0], r.tau_cmd[1:, J], r.tau_act[1:, J]
    others = np.arange(5) != J
    np.testing.assert_array_equal(r.tau_act[1:, others], r.tau_cmd[1:, others])
    m = spec.magnitude
    if spec.type == "loss_of_effectiveness":
        expected = (1.0 - m * b) * c
    elif spec.type == "bias":
        expected = c + m * b
    elif spec.type == "float":
        expected = (1.0 - b) * c
    elif spec.type == "stuck":
        hold = c[round(ONSET / DT)]
        expected = (1.0 - b) * c + b * hold
    else:  # saturation
        limit = 20.0 - b * (20.0 - m)
        expected = np.clip(c, -limit, limit)
    np.testing.assert_allclose(act, expected, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(act[b == 0.0], c[b == 0.0])


def _component_probe(spec: FaultSpec):
    scratch: dict[str, mujoco.MjData] = {}
    g = np.zeros(5)

    def probe(plant):
        m, d = plant.model, plant.data
        if spec.type == "payload":
            s = scratch.setdefault("d", mujoco.MjData(m))
            s.qpos[:], s.qvel[:] = d.qpos, 0.0
            mujoco.mj_kinematics(m, s)
            mujoco.mj_comPos(m, s)
            mujoco.mj_rne(m, s, 0, g)
            return g[0]
        if spec.type == "friction":
            return (m.dof_damping[J], d.qfrc_damper[J], d.qvel[J])
        if spec.type == "frictionloss":
            return m.dof_frictionloss[J]
        return (m.jnt_range[J].copy(), d.qpos[J], d.qvel[J])

    return probe


def _check_component(spec: FaultSpec, r, base: mujoco.MjModel) -> None:
    b, m, ex = r.beta[:-1, 0], spec.magnitude, r.extra[1:]
    if spec.type == "payload":
        total = base.body_subtreemass[base.jnt_bodyid[0]]  # all the lift (q1) carries
        expected = -base.opt.gravity[2] * (total + m * b)
        np.testing.assert_allclose(np.array(ex), expected, rtol=1e-12, atol=0)
    elif spec.type == "friction":
        damping, damper, qd = (np.array(x) for x in zip(*ex, strict=True))
        np.testing.assert_allclose(damping, base.dof_damping[J] + m * b, rtol=0, atol=1e-15)
        np.testing.assert_allclose(damper, -damping * qd, rtol=1e-12, atol=1e-15)
    elif spec.type == "frictionloss":
        np.testing.assert_allclose(np.array(ex), base.dof_frictionloss[J] + m * b, atol=1e-15)
    else:
        _check_locked(r, b, ex, base)


def _check_locked(r, b: np.ndarray, ex: list, base: mujoco.MjModel) -> None:
    engaged = b > 0.5
    starts = np.flatnonzero(engaged & ~np.r_[False, engaged[:-1]])
    assert starts.size >= 1
    for k in range(len(ex)):
        rng_k = ex[k][0]
        if engaged[k]:
            assert rng_k[0] == rng_k[1]  # limits collapsed on the engagement position
        else:
            np.testing.assert_array_equal(rng_k, base.jnt_range[J])
    first = starts[0]
    q_lock = r.q[first, J]  # the position at the start of the engaging step
    assert ex[first][0][0] == q_lock
    held = engaged.copy()
    held[first : first + 15] = False  # the soft stop settles within ~10 steps
    if held.any():
        seg = np.flatnonzero(held)
        seg = seg[seg < starts[1]] if starts.size > 1 else seg
        assert np.abs(r.q[seg + 1, J] - q_lock).max() < 2e-3


@pytest.mark.parametrize(("target", "type_", "profile"), CASES)
def test_effect_from_onset(target: str, type_: str, profile: str) -> None:
    spec = _spec(target, type_, profile)
    probe = _component_probe(spec) if target == "component" else None
    r = run([spec], STEPS, probe=probe)
    _check_beta(spec, r.t, r.beta[:, 0])
    if target == "sensor":
        _check_sensor(spec, r)
    elif target == "actuator":
        _check_actuator(spec, r)
    else:
        _check_component(spec, r, anat5())


def test_abrupt_bias_jumps_by_m_exactly_at_onset_step() -> None:
    spec = FaultSpec(target="sensor", joint="q2", type="bias", magnitude=0.02, onset=0.1)
    r = run([spec], 200)
    jump = r.y[:, 1] - r.q[:, 1]
    first = np.flatnonzero(jump)[0]
    assert r.t[first] == pytest.approx(0.1, abs=1e-12)
    np.testing.assert_allclose(jump[first:], 0.02, rtol=0, atol=1e-15)


def test_loss_of_effectiveness_halves_qfrc_actuator() -> None:
    spec = FaultSpec(
        target="actuator", joint="q4", type="loss_of_effectiveness", magnitude=0.5, onset=0.02
    )
    r = run([spec], 100)
    k = round(0.02 / DT)
    assert np.all(r.tau_act[1 : k + 1, 3] == r.tau_cmd[1 : k + 1, 3])
    assert np.all(r.tau_act[k + 1 :, 3] == 0.5 * r.tau_cmd[k + 1 :, 3])


def test_locked_joint_stops_and_holds() -> None:
    spec = FaultSpec(target="component", joint="q3", type="locked", onset=0.05)
    # q3 pushed hard (it moves ~10 rad/s at onset); no joint reaches its range.
    r = run([spec], 500, cmd=lambda k: np.array([290.0, 0.0, 5.0, 0.0, 0.0]))
    k = round(0.05 / DT)
    q_lock = r.q[k, 2]
    assert abs(r.qd[k, 2]) > 5.0
    assert np.abs(r.q[k + 20 :, 2] - q_lock).max() < 5e-4  # soft stop: small deflection
    assert np.abs(r.qd[-100:, 2]).max() < 1e-4
    assert np.abs(r.qd[-100:, 1]).max() > 1e-3  # the reaction still moves q2


def test_several_faults_on_one_actuator_compose() -> None:
    faults = [
        FaultSpec(id="loe", target="actuator", joint="q2", type="loss_of_effectiveness",
                  magnitude=0.25, onset=0.01),
        FaultSpec(id="b", target="actuator", joint="q2", type="bias", magnitude=-0.5, onset=0.02),
        FaultSpec(id="sat", target="actuator", joint="q2", type="saturation", magnitude=6.0,
                  onset=0.03),
        FaultSpec(id="s", target="sensor", joint="q2", type="bias", magnitude=0.1, onset=0.0),
    ]  # fmt: skip
    r = run(faults, 80)
    b = r.beta[:-1]
    c = r.tau_cmd[1:, 1]
    raw = (1 - 0.25 * b[:, 0]) * c - 0.5 * b[:, 1]
    limit = 20.0 - b[:, 2] * (20.0 - 6.0)
    np.testing.assert_allclose(r.tau_act[1:, 1], np.clip(raw, -limit, limit), atol=1e-12)
    np.testing.assert_allclose(r.y[:, 1] - r.q[:, 1], 0.1, atol=1e-12)


def test_intermittent_duty_over_a_long_run() -> None:
    spec = FaultSpec(
        target="sensor", joint="q2", type="bias", magnitude=0.01, onset=0.5,
        profile="intermittent", period=0.05, duty=0.3,
    )  # fmt: skip
    r = run([spec], 10_000)
    beta = r.beta[r.t >= 0.5 - 1e-9, 0]
    assert abs(beta.mean() - 0.3) < 0.005
    on = beta == 1.0
    assert np.all((r.y[r.t >= 0.5 - 1e-9, 1] - r.q[r.t >= 0.5 - 1e-9, 1] != 0) == on)
    # jittered: the window start moves from period to period
    starts = np.flatnonzero(on & ~np.r_[False, on[:-1]]) % 50
    assert np.unique(starts).size > 5


def test_incipient_follows_eq_4_7() -> None:
    rate = 3.0
    spec = FaultSpec(
        target="actuator", joint="q5", type="bias", magnitude=1.0, onset=0.2,
        profile="incipient", rate=rate,
    )  # fmt: skip
    r = run([spec], 1500)
    expected = np.where(r.t >= 0.2 - 1e-9, 1 - np.exp(-rate * np.maximum(r.t - 0.2, 0)), 0)
    assert np.abs(r.beta[:, 0] - expected).max() < 1e-9
    assert math.isclose(r.beta[-1, 0], 1 - math.exp(-rate * 1.3), abs_tol=1e-9)


@pytest.mark.parametrize("profile", ["abrupt", "incipient", "ramp", "intermittent"])
def test_beta_holds_still_over_the_interval_steady_until_claims(profile):
    """Profile.steady_until(t) is what lets the plant skip re-evaluating the actuators
    and truth.beta: β must equal β(t) at every sampled t' in [t, steady_until(t)), on
    both sides of the onset and the end (within TIME_TOL of each too), and the claimed
    intervals must cover the times outside the fault window."""
    from anat_mj.faults.profiles import TIME_TOL, Profile

    extra = {"incipient": {"rate": 2.0}, "ramp": {"ramp_time": 0.5}}.get(profile, {})
    if profile == "intermittent":
        extra = {"period": 0.2, "duty": 0.5}
    spec = FaultSpec(
        target="actuator", joint="q3", type="bias", magnitude=1.0, onset=1.0, end=2.0,
        profile=profile, **extra,
    )  # fmt: skip
    edges = [1.0, 2.0]
    times = sorted(
        {*np.linspace(0.0, 3.0, 301), *(e + d for e in edges for d in (-2e-9, -1e-9, 0.0, 1e-9))}
    )
    p = Profile(spec, np.random.default_rng(0))
    for t in times:
        until = p.steady_until(t)
        assert until >= t
        if t < 1.0 - TIME_TOL or t >= 2.0 - TIME_TOL or profile == "abrupt":
            assert until > t  # outside the window (and over an abrupt one) it holds still
        later = [x for x in times if t <= x < until]
        assert all(p.beta(x) == p.beta(t) for x in later), (t, until)
