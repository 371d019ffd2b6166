"""Detection and decision: signature tables on MuJoCo data with noise and mismatch,
actuator-fault reconstruction, persistence, calibration, the eq. 4.23 bound."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_observers_sim import nominal, run_observer, simulate

from anat_mj.errors import ScenarioError
from anat_mj.fdi import (
    DETECTORS,
    ThresholdDetector,
    calibrate_thresholds,
    calibration_path,
    eq423_bound,
    load_calibration,
    save_calibration,
)
from anat_mj.observers import OBSERVERS
from anat_mj.stages import ObserverOutput, ResidualSpec

ONSET = 1.0
BIAS = 0.02  # [m or rad], additive sensor bias
OFFSET = (50.0, 2.0, 2.0, 2.0, 2.0)  # [N, N·m], actuator offset (10 % of the rotary limit)
TH_SENSOR = 2e-3  # 20× the rotary encoder noise
TH_ACT = (25.0, 0.8, 0.8, 0.8, 0.8)


def _signature(obs_factory, fault: str, mags, threshold, persistence):
    """Measured 5×5 table: entry [k, j] = residual k alarmed after a fault on joint j;
    plus the isolations, the delays [s] and the identified magnitudes."""
    S = np.zeros((5, 5), dtype=bool)
    iso, delays, mag = [], [], []
    for j in range(5):
        run = simulate(3.0, **{fault: (j, mags[j], ONSET)})
        nom = nominal()
        obs = obs_factory()
        rec = run_observer(obs, run, nom)
        det = ThresholdDetector(threshold=threshold, persistence=persistence, startup=0.3)
        det.reset(nom, rec["spec"])
        first = None
        for k in range(run.t.size):
            out = ObserverOutput(
                rec["qhat"][k], rec["qdhat"][k], rec["fhat"][k], rec["residuals"][k]
            )
            d = det.update(run.t[k], out)
            if d.alarms.any():
                assert run.t[k] >= ONSET, f"false alarm at {run.t[k]} s: {d.alarms}"
                first = run.t[k] if first is None else first
                S[:, j] |= d.alarms
        iso.append(det.isolated[0])  # one world
        delays.append(None if first is None else first - ONSET)
        mag.append(det.magnitude[0])
    return S, iso, delays, mag


@pytest.mark.slow
@pytest.mark.parametrize("name", ["hgo", "hgo_exp"])
def test_dos_sensor_signature_is_table_3_1(name):
    S, iso, delays, mag = _signature(
        lambda: OBSERVERS[name](), "sensor", [BIAS] * 5, TH_SENSOR, 0.005
    )
    assert np.array_equal(S, np.eye(5, dtype=bool)), S.astype(int)
    assert iso == [("sensor", f"q{j + 1}") for j in range(5)]
    assert max(delays) < 0.05
    assert np.allclose(mag, BIAS, rtol=0.25), mag  # peak innovation ≈ |b|


@pytest.mark.slow
def test_gos_sensor_signature_is_table_4_1():
    S, iso, delays, mag = _signature(
        lambda: OBSERVERS["stw_tosmo"](), "sensor", [BIAS] * 5, TH_SENSOR, 0.005
    )
    assert np.array_equal(S, ~np.eye(5, dtype=bool)), S.astype(int)
    assert iso == [("sensor", f"q{j + 1}") for j in range(5)]
    assert max(delays) < 0.05
    assert np.allclose(mag, BIAS, rtol=0.25), mag


@pytest.mark.slow
def test_dos_actuator_signature_is_table_3_2():
    S, iso, delays, mag = _signature(
        lambda: OBSERVERS["stw_uio"](), "actuator", OFFSET, TH_ACT, 0.02
    )
    assert np.array_equal(S, np.eye(5, dtype=bool)), S.astype(int)
    assert iso == [("actuator", f"q{j + 1}") for j in range(5)]
    assert max(delays) < 0.6
    assert np.allclose(mag, OFFSET, rtol=0.2), mag


def _reconstruction(name: str, **kw) -> np.ndarray:
    """RMSE(Δτ̂_j − Δτ_j) / |Δτ| from 0.5 s after onset, per faulted joint j."""
    out = []
    for j in range(5):
        run = simulate(3.0, actuator=(j, OFFSET[j], ONSET))
        rec = run_observer(OBSERVERS[name](**kw), run)
        sl = run.t >= ONSET + 0.5
        err = rec["fhat"][sl, j] - run.dtau[sl, j]
        out.append(np.sqrt((err**2).mean()) / OFFSET[j])
    return np.array(out)


def test_stw_uio_reconstruction_noise_falls_as_one_over_filter_tau():
    """The fault-free floor of Δτ̂ = M z̄ scales as 1/p, not 1/√p.

    The switching term α sign e is encoder noise differentiated (its spectrum rises with
    frequency), so a first-order filter of time constant p passes a share ∝ 1/p of it;
    white chattering would give α√(h/2p). Measured (docs/thesis-notes.md): p·floor on
    q2 is 0.60–0.62 N·m·s for p = 0.05…0.8 s, so lowering the floor by k lengthens the
    step's lag e^(−t/p) by k: no p puts the rotary reconstruction within 10 %.
    """
    run = simulate(3.0)
    sl = run.t >= 0.5
    taus = (0.1, 0.2, 0.4)
    floors = []
    for p in taus:
        rec = run_observer(OBSERVERS["stw_uio"](filter_tau=p), run)
        floors.append(np.abs(rec["fhat"][sl, 1:]).max(axis=0))  # rotary joints
    product = np.asarray(taus)[:, None] * np.asarray(floors)
    # 1/p within ±15 % on every rotary joint; 1/√p would be off by √2 per doubling
    assert np.all(np.abs(product / product.mean(axis=0) - 1) < 0.15), product


@pytest.mark.slow
@pytest.mark.parametrize(
    "name,kw,measured",
    [
        # measured on this test's data (docs/thesis-notes.md): the 10 % of the issue is
        # NOT met on the rotary joints with 1e-4 rad noise; these bounds pin the figures
        ("stw_uio", {}, (0.16, 0.454, 0.351, 0.215, 0.114)),
        ("stw_tosmo", {"scheme": "dos"}, (0.168, 0.224, 0.819, 1.146, 0.249)),
    ],
)
def test_actuator_reconstruction_figures(name, kw, measured):
    ratio = _reconstruction(name, **kw)
    print(name, np.round(ratio, 3))
    assert np.all(np.isfinite(ratio))
    assert np.all(ratio <= 1.1 * np.asarray(measured)), ratio


def _detector(r=3, threshold=1.0, persistence=0.005, dt=1e-3):
    spec = ResidualSpec(tuple(f"x.r{k}" for k in range(r)), np.eye(r, dtype=bool), "sensor")

    class _Nom:
        n = r
        joint_names = tuple(f"q{k + 1}" for k in range(r))

    _Nom.dt = dt
    det = DETECTORS["threshold"](threshold=threshold, persistence=persistence)
    det.reset(_Nom(), spec)
    return det


def _feed(det, trace):
    z = np.zeros(trace.shape[1])
    return np.array(
        [
            det.update(k * 1e-3, ObserverOutput(z, z, z, r)).alarms.copy()
            for k, r in enumerate(trace)
        ]
    )


def test_persistence_suppresses_single_spikes(rng):
    trace = np.abs(rng.normal(0, 0.2, (2000, 3)))
    trace[[100, 500, 501, 900], 1] = 5.0  # single and double-tick spikes
    assert not _feed(_detector(persistence=0.005), trace).any()
    assert _feed(_detector(persistence=0.0), trace)[:, 1].sum() == 4
    trace[1200:1210, 2] = 5.0  # a real 10 ms excursion still alarms
    det = _detector(persistence=0.005)
    alarms = _feed(det, trace)
    assert alarms[:, 2].sum() == 10 - 4 and det.isolated[0] == ("sensor", "q3")


def test_calibration_hits_its_target_rate(rng, tmp_path):
    names = ("a.dos.q1", "a.dos.q2")
    train = np.abs(rng.normal(0, [1.0, 3.0], (200_000, 2)))
    for p in (1e-2, 1e-3):
        th = calibrate_thresholds(train, p, margin=1.0)
        fresh = np.abs(rng.normal(0, [1.0, 3.0], (400_000, 2)))
        rate = (fresh > th).mean(axis=0)
        assert np.all(np.abs(rate - p) < 0.15 * p + 3 * np.sqrt(p / fresh.shape[0])), rate
    th = calibrate_thresholds(train.reshape(4, -1, 2), 1e-3, margin=1.5)
    scen = tmp_path / "sensor_bias.yaml"
    path = save_calibration(
        calibration_path(scen),
        names,
        th,
        seeds=[1, 2],
        duration=40.0,
        target_false_alarm_rate=1e-3,
        margin=1.5,
    )
    assert path.name == "sensor_bias.calibration.json"
    assert json.loads(path.read_text())["provenance"]["seeds"] == [1, 2]
    assert np.array_equal(load_calibration(path, names), th)
    with pytest.raises(ScenarioError, match="missing"):
        load_calibration(path, ("a.dos.q9",))
    det = ThresholdDetector(calibration=path)
    assert det._calibration == path


def test_calibration_and_detector_validation():
    with pytest.raises(ScenarioError, match="target_false_alarm_rate"):
        calibrate_thresholds(np.ones((100, 2)), 1.5, 1.0)
    with pytest.raises(ScenarioError, match="margin"):
        calibrate_thresholds(np.ones((100, 2)), 0.1, 0.5)
    with pytest.raises(ScenarioError, match="cannot resolve"):
        calibrate_thresholds(np.ones((100, 2)), 1e-4, 1.0)
    with pytest.raises(ScenarioError, match="exactly one"):
        ThresholdDetector()
    with pytest.raises(ScenarioError, match="persistence"):
        ThresholdDetector(threshold=1.0, persistence=-1)
    with pytest.raises(ScenarioError, match="threshold"):
        _detector(threshold=[1.0, -2.0, 1.0])


def test_eq423_bound_covers_the_fault_free_reconstruction():
    """Δ̄ from the known mismatch (5 % mass, 0.02 N·m·s/rad damping, friction loss)
    bounds the mean |Δτ̂| of stw_uio on the lift (gravity-dominated mismatch), but not
    its noise peaks: eq. 4.23 ignores measurement noise (docs/thesis-notes.md)."""
    nom = nominal()
    bound = eq423_bound(
        nom,
        mass_error=0.05,
        qd_max=[0.2, 1, 1, 1, 1],
        qdd_max=[1, 5, 5, 5, 5],
        damping_error=[0, 0.02, 0.02, 0.02, 0.02],
        friction=[2, 0.02, 0.02, 0.02, 0.02],
    )
    assert bound.shape == (5,) and np.all(bound > 0)
    run = simulate(3.0)
    rec = run_observer(OBSERVERS["stw_uio"](), run, nom)
    lift = np.abs(rec["fhat"][1000:, 0])
    print("eq423 bound", np.round(bound, 3), "lift |fhat| max", lift.max())
    assert lift.mean() < bound[0] < lift.max()
