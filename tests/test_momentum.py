"""The generalized-momentum observer (``momentum``) on plain-MuJoCo anat5 runs
(tests/test_observers_sim.py: +5 % mass, +20 % damping in the nominal model, encoder
noise): it is De Luca's integral law, tracks an injected actuator torque as a
first-order lag 1/K without cross-talk, its encoder-noise floor is the one its linear
filters predict, and its parameters are validated."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_observers_sim import DT, NOISE, nominal, run_observer, simulate

from anat_mj.analysis.thesis_fdi import THESIS_DIR, scaled
from anat_mj.errors import ScenarioError
from anat_mj.fdi.thresholds import load_calibration
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario
from anat_mj.observers import OBSERVERS
from anat_mj.observers.momentum import MomentumObserver

ONSET = 1.5  # [s]


def reference_residual(run, gain: float, hz: float, second_order: bool, matched: bool):
    """r_k = K' (p_k − p_0 − I_k), I_k = I_(k−1) + dt (H[τ − β + Ṁq̇]_k + r_(k−1)), written
    out from NominalModel (mj_fullM, bias_forces) with numpy, K' dt = 1 − e^(−K dt), H the
    velocity's stage(s) (identity when not matched), started at the first tick:
    De Luca's integral form, independent of the observer's incremental recursion."""
    nom = nominal()
    a = math.exp(-2 * math.pi * hz * DT)
    k_eff = (1 - math.exp(-gain * DT)) / DT
    n = nom.n
    v1, v2 = np.zeros(n), np.zeros(n)
    M_prev = nom.mass_matrix(run.y[0]).copy()
    integral, r = np.zeros(n), np.zeros(n)
    out = np.zeros_like(run.y)
    y_prev = run.y[0]
    for k in range(run.t.size):
        y = run.y[k]
        v1 = a * v1 + (1 - a) * (y - y_prev) / DT
        v2 = a * v2 + (1 - a) * v1
        y_prev = y
        qd = v2 if second_order else v1
        M, beta = (x.copy() for x in nom.dynamics(y, qd))
        w = run.tau[k] - beta + (M - M_prev) @ qd / DT
        M_prev = M
        if k == 0:  # the start: p_0
            p0 = M @ qd
            continue
        if k == 1:
            h1, h2 = w.copy(), w.copy()
        h1 = a * h1 + (1 - a) * w
        h2 = a * h2 + (1 - a) * h1
        wf = (h2 if second_order else h1) if matched else w
        integral = integral + DT * (wf + r)
        r = k_eff * (M @ qd - p0 - integral)
        out[k] = r
    return out


@pytest.mark.parametrize(
    ("velocity", "matched"),
    [("second_order", True), ("filtered_difference", True), ("second_order", False)],
)
def test_is_the_integral_law_of_de_luca(velocity, matched):
    run = simulate(3.0, actuator=(2, 1.0, ONSET))
    obs = MomentumObserver(velocity_filter_hz=10.0, velocity=velocity, matched=matched)
    rec = run_observer(obs, run)
    ref = reference_residual(run, 10.0, 10.0, velocity == "second_order", matched)
    assert np.allclose(rec["fhat"], ref, rtol=1e-7, atol=1e-9)
    assert np.array_equal(rec["residuals"], np.abs(rec["fhat"]))
    assert np.array_equal(rec["qhat"], run.y)


@pytest.mark.parametrize(("joint", "dtau"), [(2, 1.0), (0, 30.0), (4, 0.5), (1, 2.0)])
def test_residual_tracks_the_injected_torque(joint, dtau):
    """ṙ = K(τ_f − r), seen against the same seed's fault-free run (whose r is the
    model error: mismatch, unknown friction loss, velocity lag; bounded below): from 5/K
    after onset the mean of r_j − r_j,free is Δτ within 2 %, the other joints move by
    under 3 % of Δτ at any time after onset (matched filter: no velocity-lag
    cross-talk), and r_j − r_j,free crosses (1 − e⁻¹) Δτ near 1/K: the lagged
    velocity in p = M q̇ shapes the step (measured 89 ms on the lift, up to 160 ms on
    the rotaries, where the two stages add ~32 ms and the PD's reaction the rest)."""
    K = 10.0
    run = simulate(3.0, actuator=(joint, dtau, ONSET))
    r = run_observer(MomentumObserver(gain=K), run)["fhat"]
    r0 = run_observer(MomentumObserver(gain=K), simulate(3.0))["fhat"]
    d = r - r0
    late = run.t >= ONSET + 5 / K
    assert abs(d[late, joint].mean() - dtau) < 0.02 * dtau, d[late, joint].mean()
    others = np.arange(5) != joint
    cross = np.abs(d[run.t >= ONSET][:, others]).max(axis=0)  # the transient included
    assert np.all(cross < 0.03 * dtau), cross
    assert np.all(np.abs(d[run.t < ONSET]) == 0.0)  # causal: identical before the fault
    k63 = np.argmax((run.t >= ONSET) & (d[:, joint] >= (1 - math.exp(-1)) * dtau))
    assert 0.8 / K <= run.t[k63] - ONSET <= 1 / K + 0.06, run.t[k63] - ONSET


@pytest.mark.parametrize(("joint", "dtau"), [(2, 1.0), (4, 0.5)])
def test_matched_filter_removes_the_velocity_lag_cross_talk(joint, dtau):
    """Unmatched, p = M H[q̇] lags and K M_kj (H − 1) q̇_j enters r_k when the fault
    accelerates joint j: measured 6–8 % of Δτ on a neighbour, over 3 × the matched."""

    def cross(matched: bool) -> float:
        obs = {"matched": matched}
        run = simulate(3.0, actuator=(joint, dtau, ONSET))
        d = run_observer(MomentumObserver(**obs), run)["fhat"]
        d = d - run_observer(MomentumObserver(**obs), simulate(3.0))["fhat"]
        return float(np.abs(np.delete(d[run.t >= ONSET], joint, axis=1)).max() / dtau)

    assert cross(False) > 0.05 and cross(False) > 3 * cross(True), (cross(False), cross(True))


def _noise_gain(K: float, hz: float, second_order: bool, n: int = 4000) -> float:
    """RMS of r per unit white encoder noise and unit inertia: the impulse response of
    difference → velocity stage(s) → p = q̇ → r ← r + α(Δp/dt − r), for constant M."""
    a, alpha = math.exp(-2 * math.pi * hz * DT), 1 - math.exp(-K * DT)
    x = np.zeros(n)
    x[1] = 1.0
    v1 = v2 = r = p_prev = 0.0
    h = np.zeros(n)
    for k in range(1, n):
        v1 = a * v1 + (1 - a) * (x[k] - x[k - 1]) / DT
        v2 = a * v2 + (1 - a) * v1
        p = v2 if second_order else v1
        r += alpha * ((p - p_prev) / DT - r)
        p_prev = p
        h[k] = r
    return float(np.sqrt(np.sum(h**2)))


@pytest.mark.parametrize(("velocity", "K"), [("second_order", 10.0), ("filtered_difference", 5.0)])
def test_fault_free_noise_floor_is_the_predicted_one(velocity, K):
    """Same run, observed through the true positions and through the noisy encoder:
    the difference is the observer's response to encoder noise alone, of std
    ≈ gain · sqrt(Σ_i M_ji² σ_i²) (M at the start pose), and has zero mean."""
    run = simulate(3.0)
    clean = type(run)(**{**run.__dict__, "y": run.q})
    obs = {"gain": K, "velocity": velocity}
    d = run_observer(MomentumObserver(**obs), run)["fhat"]
    d = d - run_observer(MomentumObserver(**obs), clean)["fhat"]
    d = d[run.t >= 0.5]
    M = nominal().mass_matrix(run.q[0])
    predicted = _noise_gain(K, 10.0, velocity == "second_order") * np.sqrt((M**2) @ NOISE**2)
    assert np.all(np.abs(d.std(axis=0) / predicted - 1) < 0.3), (d.std(axis=0), predicted)
    assert np.all(np.abs(d.mean(axis=0)) < 0.5 * predicted)


def test_fault_free_residual_stays_under_a_bound_over_seeds():
    """Fault-free, three seeds: |r_j| after the 0.5 s start-up under the model-error
    level of the noise-free run plus 6 σ of the predicted noise."""
    K = 10.0
    M = nominal().mass_matrix(simulate(3.0).q[0])
    sigma = _noise_gain(K, 10.0, True) * np.sqrt((M**2) @ NOISE**2)
    clean = run_observer(MomentumObserver(gain=K), simulate(3.0, noise=False))["fhat"]
    level = np.abs(clean[500:]).max(axis=0)
    for seed in (1, 2, 3):
        r = run_observer(MomentumObserver(gain=K), simulate(3.0, seed=seed))["fhat"][500:]
        assert np.all(np.abs(r).max(axis=0) < level + 6 * sigma), (seed, np.abs(r).max(0))


def test_identity_signature_and_names():
    obs = OBSERVERS["momentum"]()
    spec = obs.reset(nominal(), np.array([0.9, 0.2, -0.3, 0.4, -0.2]), np.zeros(5))
    assert spec.names == tuple(f"momentum.tau{j}" for j in range(1, 6))
    assert spec.signature.dtype == bool and np.array_equal(spec.signature, np.eye(5, dtype=bool))
    assert spec.isolates == "actuator"


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"gain": 0.0}, r"momentum\.gain: .*got 0\.0"),
        ({"gain": -5}, r"momentum\.gain: .*got -5"),
        ({"gain": True}, r"momentum\.gain: expected numbers, not booleans, got True"),
        ({"gain": "fast"}, r"momentum\.gain: .*got 'fast'"),
        ({"gain": [[1.0]]}, r"momentum\.gain"),
        ({"velocity_filter_hz": 0}, r"momentum\.velocity_filter_hz: .*got 0"),
        ({"velocity_filter_hz": float("nan")}, r"momentum\.velocity_filter_hz: .*got nan"),
        ({"velocity": "kalman"}, r"momentum\.velocity: expected one of .*got 'kalman'"),
        ({"matched": 1}, r"momentum\.matched: expected true or false, got 1"),
    ],
)
def test_bad_parameters_are_refused_at_construction(params, match):
    with pytest.raises(ScenarioError, match=match):
        MomentumObserver(**params)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"gain": [10.0, 10.0]}, r"momentum\.gain: expected a number or 5 numbers, got \[10"),
        ({"velocity_filter_hz": 500.0}, r"momentum\.velocity_filter_hz: expected < .*500 Hz"),
        ({"qdhat0": [0.0, 0.0]}, r"momentum\.qdhat0: expected 5 finite numbers, got \[0"),
    ],
)
def test_bad_parameters_against_the_robot_are_refused_at_reset(params, match):
    obs = MomentumObserver(**params)
    with pytest.raises(ScenarioError, match=match):
        obs.reset(nominal(), np.zeros(5), np.zeros(5))


def test_scenario_key_is_named():
    path = THESIS_DIR / "ch3_momentum_actuator_q3.yaml"
    data = scaled(path)
    data["fdi"]["observer"] = {"type": "momentum", "gain": [1.0, 2.0]}
    with pytest.raises(ScenarioError, match=r"fdi\.observer: momentum\.gain"):
        parse_scenario(data, str(path))


def test_thesis_momentum_scenarios_give_the_identity():
    """The ch3_momentum scenarios, shortened, with their committed calibration: every
    fault detected and isolated on its own joint within 0.1 s, the identity signature
    (table 3.2's), no alarm before onset, no false alarm on two fault-free seeds."""
    from anat_mj.analysis.thesis_fdi import SCHEMES, measure

    scheme = next(s for s in SCHEMES if s.key == "ch3_momentum")
    res = measure((scheme,), runs=2, jobs=2, duration=6.0, onset=3.0)[scheme.key]
    assert np.array_equal(np.array(res["matrix"]), np.eye(5, dtype=int)), res["matrix"]
    for f in res["faults"]:
        m = f["metrics"]
        assert not f["alarm_before_onset"] and m["isolation_correct"], f["source"]
        assert m["detection_delay"] < 0.1, (f["source"], m["detection_delay"])
        assert f["rmse_ratio"] < 0.05, (f["source"], f["rmse_ratio"])
    assert [f["false_alarms"] for f in res["free"]] == [0, 0]


def test_a_corrected_reading_is_no_jump_in_r():
    """The supervisor's correction of a biased reading (remap_sensor): a 0.05 rad step
    of y on q3 is a velocity spike and an r transient (measured 9.6 N·m) unless the
    observer moves into the new coordinates; remapped, r stays within 0.03 N·m of the
    same run without the step (measured 0.021: the model at the shifted q3)."""
    run = simulate(3.0)
    k0, bias = 1500, 0.05
    stepped = run.y.copy()
    stepped[k0:, 2] += bias
    base = run_observer(MomentumObserver(), run)["fhat"][k0:]

    def observe(remap: bool) -> np.ndarray:
        obs = MomentumObserver()
        obs.reset(nominal(), run.y[0], run.tau[0])
        out = np.zeros((run.t.size - k0, 5))
        for k in range(run.t.size):
            if remap and k == k0:
                assert obs.remap_sensor(0, 2, 1.0, bias)  # world 0 of one
            o = obs.update(run.t[k], stepped[k], run.tau[k])
            if k >= k0:
                out[k - k0] = o.fhat
        return out

    jump, remapped = (np.abs(observe(r) - base).max() for r in (False, True))
    assert jump > 1.0  # the step: K M Δq̇, N·m
    # what is left: the model at y' (q3 off by 0.05 rad) against the base run's
    assert remapped < 0.03 and remapped < jump / 200


def test_runs_in_a_multi_bank_run():
    """First of two banks (fdi.observer/detector lists; the first bank's qdhat drives
    the PD, as in its calibration): the actuator fault is isolated on its own joint and
    only that momentum residual fires. (Second behind stw_tosmo, the PD reads the
    TOSMO's x̂2, a closed loop the ch3_momentum thresholds were not calibrated in.)"""
    path = THESIS_DIR / "ch3_momentum_actuator_q3.yaml"
    data = scaled(path, 1.6, 1.2)
    det = data["fdi"]["detector"]
    # the single-bank calibration's thresholds, as numbers: its fingerprint is of the
    # single-bank scenario, and the loader rightly calls it stale for a bank list
    names = [f"momentum.tau{j}" for j in range(1, 6)]
    det["threshold"] = load_calibration(det.pop("calibration"), names).tolist()
    data["fdi"]["observer"] = [{"type": "momentum"}, {"type": "stw_tosmo"}]
    data["fdi"]["detector"] = [det, {"type": "threshold", "threshold": 1.0}]
    res = run_scenario(parse_scenario(data, str(path)))
    m = res.summary["metrics"]["actuator_bias_q3"]
    assert res.status == "ok" and m["isolated_as"] == {"target": "actuator", "joint": "q3"}
    assert [r for r in m["residuals_fired"] if r.startswith("momentum")] == ["momentum.tau3"]
    assert res.summary["isolations"][0]["bank"] == "momentum"


def test_velocity_converges_from_a_wrong_initial_velocity():
    """qdhat0 off by 0.5 /s: after 1 s the velocity a controller reads (the first stage)
    tracks the truth, and r has forgotten the start (e^(−K·1 s))."""
    run = simulate(2.0)
    rec = run_observer(MomentumObserver(qdhat0=np.full(5, 0.5)), run)
    ref = run_observer(MomentumObserver(), run)
    late = run.t >= 1.0
    vrms = np.sqrt(((rec["qdhat"][late] - run.qd[late]) ** 2).mean(axis=0))
    assert np.all(vrms < 0.05), vrms
    assert np.abs(rec["fhat"][late] - ref["fhat"][late]).max() < 1e-2  # 4.7e-3 N on q1
