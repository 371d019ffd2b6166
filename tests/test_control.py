"""Controllers on a plain MuJoCo loop with the exact nominal model (no runner).

The loop: the plant is anat5 itself, the controller gets the true q, q̇ (an ideal
observer: these tests are about the control laws) and its own NominalModel of the
same MjModel, with Coulomb friction removed from both (the nominal model has no
frictionloss term, so only then is it exact). τ is clipped to the limits as the runner
does; an optional external force enters through qfrc_applied.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from anat_mj.control import CONTROLLERS
from anat_mj.control.stw_sosm import STWSOSM, eq432_gains, eq432_k2_bound
from anat_mj.errors import ScenarioError
from anat_mj.model import build
from anat_mj.model.nominal import NominalModel
from anat_mj.stages import ControlInput, ReferenceSample

DT = 0.001
HOME = np.array([0.9, 0.0, 0.0, 0.0, 0.0])
OFFSET = np.array([0.02, 0.1, -0.1, 0.08, -0.06])


def exact_model() -> mujoco.MjModel:
    m = build(4, True, False)
    m.dof_frictionloss[:] = 0.0
    m.opt.timestep = DT
    return m


def make_input(n: int) -> ControlInput:
    ref = ReferenceSample(HOME.copy(), np.zeros(n), np.zeros(n))
    return ControlInput(
        t=0.0,
        q=np.zeros(n),
        qd=np.zeros(n),
        fhat=np.zeros(n),
        reference=ref,
        sensor_ok=np.ones(n, bool),
        accommodate=np.zeros(n, bool),
    )


def simulate(ctrl, q0, seconds, disturbance=None, probe=None):
    """Run the loop; return times (T,), errors q − q_ref (T, n) and probe values."""
    m = exact_model()
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    nominal = NominalModel(m, DT)
    ctrl.reset(nominal)
    u = make_input(m.nv)
    lim = nominal.torque_limit
    steps = round(seconds / DT)
    t, err, extra = np.zeros(steps), np.zeros((steps, m.nv)), []
    for k in range(steps):
        u.t = d.time
        u.q[:] = d.qpos
        u.qd[:] = d.qvel
        d.ctrl[:] = np.clip(ctrl.compute(u), -lim, lim)
        if disturbance is not None:
            d.qfrc_applied[:] = disturbance
        t[k], err[k] = d.time, d.qpos - HOME
        if probe is not None:
            extra.append(probe(ctrl).copy())
        mujoco.mj_step(m, d)
    return t, err, np.array(extra)


def test_registry_names():
    assert set(CONTROLLERS) == {
        "pd",
        "computed_torque",
        "smc_ftc",
        "stw_sosm_ftc",
        "smc",
        "stw_sosm",
    }


def test_computed_torque_matches_designed_second_order_response():
    # Kp = 100, Kd = 20: ωn = 10 rad/s, ζ = 1, so e(t) = e0 (1 + ωn t) e^(−ωn t).
    ctrl = CONTROLLERS["computed_torque"](kp=100.0, kd=20.0)
    t, err, _ = simulate(ctrl, HOME + OFFSET, 1.0)
    wn = 10.0
    designed = OFFSET * ((1 + wn * t) * np.exp(-wn * t))[:, None]
    assert np.abs(err - designed).max() <= 0.01 * np.abs(OFFSET).max()


def test_smc_reaches_the_surface_in_finite_time():
    lam, nu = 5.0, 2.0
    ctrl = CONTROLLERS["smc"](lam=lam, nu=nu)
    t, err, s = simulate(ctrl, HOME + OFFSET, 1.5, probe=lambda c: c.s[0])  # one world
    s0 = np.abs(lam * OFFSET)
    reach = s0 / nu  # ṡ = −ν sign s exactly with the exact model
    for j in range(5):
        before = t < 0.8 * reach[j]
        after = t >= 1.1 * reach[j]
        assert np.all(np.abs(s[before, j]) > 0.1 * s0[j]), f"q{j + 1} reached too early"
        assert np.abs(s[after, j]).max() < 5 * nu * DT, f"q{j + 1}: s not held at 0"
    # on the surface, e decays as e^(−λ t)
    k = np.searchsorted(t, 1.4)
    k0 = np.searchsorted(t, 1.1 * reach.max())
    expected = err[k0] * np.exp(-lam * (t[k] - t[k0]))
    assert np.allclose(err[k], expected, atol=5e-4)


def test_stw_integrator_converges_to_minus_the_disturbance():
    d_force = np.array([20.0, 0.05, -0.03, 0.02, 0.01])  # N, N·m
    nominal = NominalModel(exact_model(), DT)
    rho = np.linalg.solve(nominal.mass_matrix(HOME).copy(), d_force)  # [m/s², rad/s²]
    eps = 1.5 * np.abs(rho)  # per joint, so each integrator's step fits its ρ
    ctrl = STWSOSM(lam=5.0, epsilon_bar=eps.tolist())
    t, err, z2 = simulate(ctrl, HOME + 0.2 * OFFSET, 4.0, d_force, lambda c: c.z2[0])
    tail = t >= 3.0
    # z2 switches by ±k2·dt per tick around −ρ; its mean must sit within 5 % of −ρ
    assert np.all(np.abs(z2[tail].mean(axis=0) + rho) <= 0.05 * np.abs(rho))
    assert np.abs(err[tail]).max() < 1e-3
    assert np.abs(ctrl.s).max() < 5e-3


@pytest.mark.parametrize("anti_windup", [True, False])
def test_anti_windup_keeps_z2_bounded_under_saturation(anti_windup):
    # −25 N·m on q2 against a 20 N·m limit: the actuator stays saturated.
    d_force = np.array([0.0, -25.0, 0.0, 0.0, 0.0])
    ctrl = STWSOSM(lam=5.0, epsilon_bar=2.0, anti_windup=anti_windup)
    t, _, z2 = simulate(ctrl, HOME, 3.0, d_force, lambda c: c.z2[0])
    # q2 rests on its joint limit with τ2 saturated from about 0.3 s on
    growth = np.abs(z2[-1] - z2[np.searchsorted(t, 1.0)])
    k2 = ctrl.k2[1]
    if anti_windup:
        # every joint held (no windup through M's coupling): < 50 ms of integration in 2 s
        assert growth.max() < 0.05 * k2
    else:
        assert growth[1] > 1.5 * k2  # the reference: it winds up at k2 per second


@pytest.mark.parametrize("name", ["smc", "stw_sosm"])
def test_passive_variants_ignore_fhat(name, rng):
    nominal = NominalModel(exact_model(), DT)
    outputs = []
    for fhat, acc in ((np.zeros(5), False), (rng.normal(0, 5, 5), True)):
        ctrl = CONTROLLERS[name]()
        ctrl.reset(nominal)
        u = make_input(5)
        u.q[:] = HOME + OFFSET
        u.qd[:] = 0.1
        u.fhat[:] = fhat
        u.accommodate[:] = acc
        outputs.append([ctrl.compute(u).copy() for _ in range(3)])
    assert np.array_equal(outputs[0], outputs[1])


@pytest.mark.parametrize("name", ["smc_ftc", "stw_sosm_ftc"])
def test_active_variants_compensate_minus_fhat(name, rng):
    nominal = NominalModel(exact_model(), DT)
    fhat = rng.normal(0, 2, 5)
    taus = []
    for f in (np.zeros(5), fhat):
        ctrl = CONTROLLERS[name]()
        ctrl.reset(nominal)
        u = make_input(5)
        u.q[:] = HOME + OFFSET
        u.fhat[:] = f
        taus.append(ctrl.compute(u).copy())
    assert np.allclose(taus[1] - taus[0], -fhat)
    # compensation: isolated → only the supervisor's accommodated joints
    ctrl = CONTROLLERS[name](compensation="isolated")
    ctrl.reset(nominal)
    u = make_input(5)
    u.q[:] = HOME + OFFSET
    u.fhat[:] = fhat
    u.accommodate[:] = [False, False, True, False, False]
    tau = ctrl.compute(u).copy()
    assert np.allclose(ctrl.u_c, [0, 0, -fhat[2], 0, 0])
    if name == "smc_ftc":
        expected = taus[0].copy()
        expected[2] -= fhat[2]
        assert np.allclose(tau, expected)
    else:
        # STW: the switch-on is bumpless; f̂ moves into the integrator's coordinates
        # (z2 += M⁻¹ f̂ e3), so τ is continuous on that tick and u_c carries f̂ after it
        assert np.allclose(tau, taus[0])
        shift = np.linalg.solve(nominal.mass_matrix(u.q), [0, 0, fhat[2], 0, 0])
        reference = CONTROLLERS[name]()
        reference.reset(nominal)
        u0 = make_input(5)
        u0.q[:] = HOME + OFFSET
        reference.compute(u0)
        assert np.allclose(ctrl.z2 - reference.z2, shift)
        # switched off again (the guard undid it): bumpless back, τ without u_c
        before = ctrl.compute(u).copy()
        u.accommodate[:] = False
        after = ctrl.compute(u).copy()
        assert np.allclose(ctrl.u_c, 0.0)
        # q3's command moves by one integrator step, not by f̂3 (it would without it)
        assert abs(after[2] - before[2]) < 0.1 * abs(fhat[2])


def test_compute_reuses_its_output_array():
    nominal = NominalModel(exact_model(), DT)
    for name in ("computed_torque", "smc_ftc", "stw_sosm_ftc"):
        ctrl = CONTROLLERS[name]()
        ctrl.reset(nominal)
        u = make_input(5)
        assert ctrl.compute(u) is ctrl.compute(u)


@pytest.mark.parametrize(
    ("name", "params", "key"),
    [
        ("computed_torque", {"kp": -1.0}, "kp"),
        ("computed_torque", {"kd": "fast"}, "kd"),
        ("smc_ftc", {"lam": 0.0}, "lam"),
        ("smc_ftc", {"nu": float("nan")}, "nu"),
        ("smc_ftc", {"compensation": "sometimes"}, "compensation"),
        ("smc", {"nu": [1.0, -2.0]}, "nu"),
        ("stw_sosm_ftc", {"epsilon_bar": -1.0}, "epsilon_bar"),
        ("stw_sosm_ftc", {"k1": 1.0, "k2": 100.0, "epsilon_bar": 1.0}, "k1"),
        ("stw_sosm_ftc", {"k1": 3.0, "k2": 10.0, "epsilon_bar": 1.0}, "k2"),
        ("stw_sosm_ftc", {"k1": 3.0}, "k1"),
        ("stw_sosm_ftc", {"anti_windup": "yes"}, "anti_windup"),
        ("stw_sosm", {"lam": True}, "lam"),
    ],
)
def test_bad_parameters_raise_naming_the_key(name, params, key):
    with pytest.raises(ScenarioError, match=key):
        CONTROLLERS[name](**params)


def test_wrong_gain_length_raises_at_reset():
    ctrl = CONTROLLERS["smc_ftc"](nu=[1.0, 2.0, 3.0])
    with pytest.raises(ScenarioError, match="nu"):
        ctrl.reset(NominalModel(exact_model(), DT))


def test_eq432_default_gains_satisfy_the_condition():
    k1, k2 = eq432_gains(np.array([0.5, 1.4, 3.0]))
    eps = np.array([0.5, 1.4, 3.0])
    assert np.all(k1 > 2 * eps)
    assert np.all(k2 > eq432_k2_bound(k1, eps))


def test_exact_fault_estimate_with_true_velocity_leaves_tracking_unchanged():
    # The separation behind docs/control.md "Why claim (b) fails": given the true q̇ and
    # f̂ equal to the actuator bias (2 N·m on q3, the ch4 fault: 103 rad/s² on q3), the
    # active law cancels it exactly; the ch4 transient is the observer's, not u_c's sign.
    d_force = np.array([0.0, 0.0, 2.0, 0.0, 0.0])
    errs = []
    for force in (None, d_force):
        ctrl = CONTROLLERS["stw_sosm_ftc"]()
        if force is not None:
            compute = ctrl.compute

            def with_fhat(u, compute=compute):
                u.fhat[:] = d_force
                return compute(u)

            ctrl.compute = with_fhat
        _, err, _ = simulate(ctrl, HOME + 0.2 * OFFSET, 1.0, force)
        errs.append(err)
    assert np.abs(errs[1] - errs[0]).max() < 1e-6


def test_computed_torque_always_subtracts_fhat_and_loop_leaves_it_to_the_loop():
    nominal = NominalModel(exact_model(), DT)
    n = nominal.n
    fhat = np.array([3.0, 0.2, -0.1, 0.05, 0.02])
    taus = {}
    for compensation in ("loop", "always"):
        ctrl = CONTROLLERS["computed_torque"](kp=100.0, kd=20.0, compensation=compensation)
        ctrl.reset(nominal)
        u = make_input(n)
        u.q[:] = HOME + OFFSET
        u.fhat = fhat
        taus[compensation] = ctrl.compute(u).copy()
        assert ctrl.fault_compensation == compensation
    np.testing.assert_allclose(taus["always"], taus["loop"] - fhat, rtol=0, atol=1e-12)


def test_a_disturbance_observer_based_computed_torque_cancels_a_constant_disturbance():
    """With f̂ the true disturbance, the always-compensated law is the exact computed
    torque again: the designed response with the disturbance applied."""
    d_force = np.array([20.0, 0.5, -0.3, 0.2, 0.1])
    ctrl = CONTROLLERS["computed_torque"](kp=100.0, kd=20.0, compensation="always")

    class Ideal:  # the compensation's input: the applied disturbance itself
        def __getattr__(self, name):
            return getattr(ctrl, name)

        def reset(self, nominal):
            ctrl.reset(nominal)

        def compute(self, u):
            u.fhat = d_force
            return ctrl.compute(u)

    t, err, _ = simulate(Ideal(), HOME + OFFSET, 1.0, d_force)
    designed = OFFSET * ((1 + 10.0 * t) * np.exp(-10.0 * t))[:, None]
    assert np.abs(err - designed).max() <= 0.01 * np.abs(OFFSET).max()


def test_computed_torque_refuses_an_unknown_compensation():
    with pytest.raises(ScenarioError, match=r"computed_torque.compensation: expected 'loop'"):
        CONTROLLERS["computed_torque"](compensation="sometimes")
