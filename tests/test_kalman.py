"""The extended Kalman filter's innovation test (``kalman``): it is the EKF written out
per world with NominalModel, fault-free its innovation has the statistics the filter
claims (and a filter with too little process noise fails that check), the committed
calibration gives no false alarm on held-out seeds, a 2 N·m actuator bias on q3 is
detected and isolated to q3 alone, a batch equals its worlds alone bit for bit, it
cannot reach the plant, and bad parameters are refused with their key path."""

from __future__ import annotations

import copy
import math

import kalman_probe
import numpy as np
import pytest
from test_batch import _assert_same
from test_observers_sim import DT, nominal, run_observer, simulate

from anat_mj.analysis.thesis_fdi import THESIS_DIR, scaled
from anat_mj.errors import ScenarioError
from anat_mj.fdi.thresholds import load_calibration
from anat_mj.loop.batch import run_batch
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario
from anat_mj.observers import OBSERVERS
from anat_mj.observers.kalman import (
    DEFAULT_PROCESS_NOISE,
    INITIAL_VELOCITY_STD,
    JACOBIAN_STEP,
    KalmanObserver,
    datasheet_noise,
)

FREE = THESIS_DIR / "ch3_kalman_fault_free.yaml"
FAULT_Q3 = THESIS_DIR / "ch3_kalman_actuator_q3.yaml"
#: Ticks of the start-up (1 s at dt = 1 ms) left out of the statistics, as the detector does.
STARTUP = 1000


class _Inputs:
    """The observer's inputs of a recorded run: τ over the period ending at tick k is
    the command computed at k − 1 (zeros at the first tick), as in the loop."""

    def __init__(self, run):
        self.t, self.y = run.t, run.y
        self.tau = np.vstack([np.zeros(run.tau.shape[1]), run.tau[:-1]])
        self.q, self.qd, self.dtau = run.q, run.qd, run.dtau


def reference_ekf(run: _Inputs, sw: np.ndarray, sy: np.ndarray, window: float, ticks: int):
    """The EKF of docs/observers.md, one world, with NominalModel and numpy: the
    acceleration by ``forward_acceleration``, its Jacobian by forward differences, Joseph
    update, u = M K_q̇ e / dt normalised by √diag(L S Lᵀ), exponential window."""
    nom, n = nominal(), 5
    x = np.r_[run.y[0], np.zeros(n)]
    P = np.diag(np.r_[sy**2, np.full(n, INITIAL_VELOCITY_STD**2)])
    R, G = np.diag(sy**2), np.vstack([0.5 * DT * DT * np.eye(n), DT * np.eye(n)])
    Qd, H = G @ np.diag(sw**2) @ G.T, np.hstack([np.eye(n), np.zeros((n, n))])
    alpha = 1 - math.exp(-DT / window)
    s, f = np.zeros(n), np.zeros(n)
    out = {k: np.zeros((ticks, n)) for k in ("qhat", "qdhat", "fhat", "residuals")}
    for k in range(ticks):
        tau = run.tau[k]
        if k:
            q, v = x[:n], x[n:]
            a = nom.forward_acceleration(q, v, tau)
            J = np.zeros((n, 2 * n))
            for i in range(2 * n):
                dx = np.zeros(2 * n)
                dx[i] = JACOBIAN_STEP
                J[:, i] = (
                    nom.forward_acceleration(q + dx[:n], v + dx[n:], tau) - a
                ) / JACOBIAN_STEP
            F = np.eye(2 * n)
            F[:n, n:] += DT * np.eye(n)
            F[:n] += 0.5 * DT * DT * J
            F[n:] += DT * J
            M = nom.mass_matrix(q).copy()
            x = np.r_[q + DT * v + 0.5 * DT * DT * a, v + DT * a]
            P = F @ P @ F.T + Qd
        e = run.y[k] - x[:n]
        S = P[:n, :n] + R
        K = P[:, :n] @ np.linalg.inv(S)
        x = x + K @ e
        IKH = np.eye(2 * n) - K @ H
        P = IKH @ P @ IKH.T + K @ R @ K.T
        if k:
            L = M @ K[n:] / DT
            u = L @ e
            s = (1 - alpha) * s + alpha * u / np.sqrt(np.diag(L @ S @ L.T))
            f = (1 - alpha) * f + alpha * u
        out["qhat"][k], out["qdhat"][k], out["fhat"][k] = x[:n], x[n:], f
        out["residuals"][k] = np.abs(s) * math.sqrt((2 - alpha) / alpha)
    return out


def test_is_the_ekf_written_out_per_world():
    """300 ticks of a plain-MuJoCo run with a 2 N·m fault on q3 from tick 150: every
    output equals the per-world EKF (mj_solveM against np.linalg.solve: rounding only)."""
    run = _Inputs(simulate(3.0, actuator=(2, 2.0, 0.15)))
    sw, sy = np.array(DEFAULT_PROCESS_NOISE), datasheet_noise(nominal().model)
    ticks = 300
    short = type("Run", (), {"t": run.t[:ticks], "y": run.y[:ticks], "tau": run.tau[:ticks]})
    rec = run_observer(KalmanObserver(), short)
    ref = reference_ekf(run, sw, sy, 0.02, ticks)
    # atol: the residual is |s| (unit variance); near its zero crossings only the
    # absolute error means anything (measured ≤ 6e-9, from the Jacobian's differences)
    for key, atol in (("qhat", 1e-9), ("qdhat", 1e-9), ("fhat", 1e-7), ("residuals", 1e-7)):
        np.testing.assert_allclose(rec[key], ref[key], rtol=1e-6, atol=atol, err_msg=key)
    assert rec["residuals"][200:, 2].max() > 5.0  # the fault is in what was compared


def _free_run(seed: int, duration: float, **observer):
    """A fault-free ch3_kalman run through the probe: (T, n) ν and (T,) NIS after the
    start-up, and the run's result."""
    data = scaled(FREE, duration)
    data["seed"] = seed
    data["fdi"]["observer"] = {"type": "kalman_probe:ProbeKalman", **observer}
    # the committed calibration's thresholds as numbers: its fingerprint names the
    # built-in type, and the loader rightly calls it stale for the probe
    det = data["fdi"]["detector"]
    names = [f"kalman.tau{j}" for j in range(1, 6)]
    det["threshold"] = load_calibration(det.pop("calibration"), names).tolist()
    kalman_probe.clear()
    res = run_scenario(parse_scenario(data, str(FREE)))
    nu = np.array(kalman_probe.NU)[STARTUP:, 0]
    return nu, np.array(kalman_probe.NIS)[STARTUP:, 0], res


def _lag1(x: np.ndarray) -> np.ndarray:
    x = x - x.mean(axis=0)
    return (x[1:] * x[:-1]).sum(axis=0) / (x * x).sum(axis=0)


def test_fault_free_innovation_is_consistent_and_no_false_alarm():
    """Default noise and mismatch, seed 3, 5 s: ν_j = e_j/√S_jj has variance 1 within
    5 σ of the sample variance of N white unit normals (5 √(2/N) = 0.11 at N = 4000)
    plus 0.05 for what the white process noise does not model (the mismatch is a
    slow force; measured 0.90–1.11 on seeds 0, 1), a lag-1 correlation under 0.15
    (white: 1/√N = 0.016; measured −0.09 to 0.05), and E[NIS] = n = 5 within 0.3
    (measured 4.8–5.0). With the committed calibration the run has no false alarm."""
    nu, nis, res = _free_run(3, 5.0)
    N = nu.shape[0]
    bound = 5 * math.sqrt(2 / N) + 0.05
    assert np.all(np.abs(nu.var(axis=0) - 1) < bound), (nu.var(axis=0), bound)
    assert np.all(np.abs(_lag1(nu)) < 0.15), _lag1(nu)
    assert abs(nis.mean() - 5) < 0.3, nis.mean()
    assert res.status == "ok" and res.summary["false_alarms"] == 0
    alarms = [k for k in res.columns if k.startswith("alarm.")]
    assert len(alarms) == 5 and not any(res.columns[k].any() for k in alarms)


def test_too_little_process_noise_fails_the_consistency_check():
    """The check above can fail: with σ_w ten times under the default the mismatch is
    no longer covered and ν is too wide or correlated on some joint."""
    nu, _, _ = _free_run(3, 3.0, process_noise=[s / 10 for s in DEFAULT_PROCESS_NOISE])
    N = nu.shape[0]
    too_wide = np.abs(nu.var(axis=0) - 1) >= 5 * math.sqrt(2 / N) + 0.05
    assert np.any(too_wide | (np.abs(_lag1(nu)) >= 0.15)), (nu.var(axis=0), _lag1(nu))


def test_false_alarm_free_on_a_held_out_seed():
    """Seed 7 (not a calibration seed, 1000–1019), 8 s: no residual over its threshold."""
    data = scaled(FREE, 8.0)
    res = run_scenario(parse_scenario(data, str(FREE)), seed=7)
    assert res.status == "ok" and res.summary["false_alarms"] == 0, res.summary["false_alarms"]


def test_actuator_bias_on_q3_is_detected_and_isolated_to_q3():
    """ch3_kalman_actuator_q3 (2 N·m at 3 s), 4.5 s, committed calibration: detected and
    isolated as actuator q3 within 0.1 s, only kalman.tau3 fires, nothing before the
    onset, and f̂3 from 0.5 s after the onset is the bias within 10 %."""
    res = run_scenario(parse_scenario(scaled(FAULT_Q3, 4.5), str(FAULT_Q3)))
    m = res.summary["metrics"]["actuator_bias_q3"]
    assert m["detected"] and m["isolated_as"] == {"target": "actuator", "joint": "q3"}
    assert m["residuals_fired"] == ["kalman.tau3"], m["residuals_fired"]
    assert m["detection_delay"] < 0.1 and m["isolation_delay"] < 0.1, m
    c = res.columns
    before = c["t"] < 3.0
    assert not any(c[f"alarm.kalman.tau{j}"][before].any() for j in range(1, 6))
    late = c["t"] >= 3.5
    assert abs(c["fhat.q3"][late].mean() - 2.0) < 0.2, c["fhat.q3"][late].mean()


def test_a_batch_equals_its_worlds_alone():
    """Three worlds (the q3 fault at two seeds, one fault-free): every column, summary
    and event of each equals run_scenario's, bit for bit."""
    fault = parse_scenario(scaled(FAULT_Q3, 2.0, onset=1.3), str(FAULT_Q3))
    free = parse_scenario(scaled(FREE, 1.5), str(FREE))
    scenarios, seeds = [fault, free, copy.deepcopy(fault)], [4, 4, 9]
    batch = run_batch(scenarios, seeds)
    assert batch[0].summary["detections"] and not batch[1].summary["detections"]
    for result, scenario, seed in zip(batch, scenarios, seeds, strict=True):
        _assert_same(result, run_scenario(scenario, seed))


def test_cannot_reach_the_plant(monkeypatch):
    """Nothing reachable from the observer and its inputs is the plant's MjModel or
    MjData (tests/test_runner.py's check, for this stage)."""
    from test_runner import _walk

    from anat_mj.plant import plant as plant_module

    plants: list[object] = []
    original = plant_module.Plant.__init__

    def spy(self, *args, **kwargs):
        original(self, *args, **kwargs)
        plants.append(self)

    monkeypatch.setattr(plant_module.Plant, "__init__", spy)
    _free_run(0, 0.01)
    owned = {id(o) for o in _walk(plants[-1]) if type(o).__name__ in ("MjData", "MjModel")}
    assert owned and len(kalman_probe.SEEN) == 3
    assert all(not (seen & (owned | {id(plants[-1])})) for seen in kalman_probe.SEEN)


def test_identity_signature_and_names():
    spec = OBSERVERS["kalman"]().reset(
        nominal(), np.array([0.9, 0.2, -0.3, 0.4, -0.2]), np.zeros(5)
    )
    assert spec.names == tuple(f"kalman.tau{j}" for j in range(1, 6))
    assert np.array_equal(spec.signature, np.eye(5, dtype=bool)) and spec.isolates == "actuator"


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"process_noise": 0.0}, r"kalman\.process_noise: .*got 0\.0"),
        ({"process_noise": True}, r"kalman\.process_noise: expected numbers, not booleans"),
        ({"process_noise": "big"}, r"kalman\.process_noise: .*got 'big'"),
        ({"measurement_noise": -1e-4}, r"kalman\.measurement_noise: .*got -0\.0001"),
        ({"measurement_noise": [[1e-4]]}, r"kalman\.measurement_noise"),
        ({"window": 0}, r"kalman\.window: expected a finite number > 0, got 0"),
        ({"window": float("inf")}, r"kalman\.window: .*got inf"),
    ],
)
def test_bad_parameters_are_refused_at_construction(params, match):
    with pytest.raises(ScenarioError, match=match):
        KalmanObserver(**params)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"process_noise": [1.0, 1.0]}, r"kalman\.process_noise: expected a number or 5 numbers"),
        ({"measurement_noise": [1e-4] * 4}, r"kalman\.measurement_noise: expected a number or 5"),
        ({"window": 1e-4}, r"kalman\.window: expected >= the control period 0\.001 s"),
    ],
)
def test_bad_parameters_against_the_robot_are_refused_at_reset(params, match):
    with pytest.raises(ScenarioError, match=match):
        KalmanObserver(**params).reset(nominal(), np.zeros(5), np.zeros(5))


def test_scenario_key_is_named():
    data = scaled(FAULT_Q3)
    data["fdi"]["observer"] = {"type": "kalman", "window": -1}
    with pytest.raises(ScenarioError, match=r"fdi\.observer: kalman\.window"):
        parse_scenario(data, str(FAULT_Q3))
    data["fdi"]["observer"] = {"type": "kalman", "procces_noise": 1.0}
    with pytest.raises(ScenarioError, match=r"did you mean 'process_noise'"):
        parse_scenario(data, str(FAULT_Q3))
