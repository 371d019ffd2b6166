"""Threshold-free per-run detection scores (anat_mj/record/scores.py): the peak score is
the largest threshold multiple at which the detector, with its persistence, alarms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import anat_mj
from anat_mj.faults import FaultSpec
from anat_mj.record.scores import peak_score, run_scores

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "thesis" / "ch3_momentum_actuator_q3.yaml"


def test_the_peak_score_is_the_largest_running_minimum_over_the_persistence_window():
    s = np.array([[0.5], [3.0], [2.0], [4.0], [1.0], [5.0]])
    every = np.ones(6, bool)
    assert peak_score(s, every, 1) == 5.0
    assert peak_score(s, every, 2) == 2.0  # min(3, 2) and min(2, 4) beat min(4, 1)
    assert peak_score(s, every, 3) == 2.0
    # only windows wholly inside the ticks count
    assert peak_score(s, np.array([0, 0, 0, 1, 1, 1], bool), 2) == 1.0
    assert peak_score(s, np.array([1, 0, 1, 0, 1, 0], bool), 2) is None


def test_synthetic_columns_give_the_analytic_scores():
    t = np.arange(1000) * 1e-3
    residual = np.where(t >= 0.6, 3.0, 0.4)  # three times the threshold from the onset
    columns = {
        "t": t,
        "residual.r.tau3": residual,
        "threshold.r.tau3": np.full(t.size, 0.5),
        "fault.f": (t >= 0.6).astype(float),
    }
    fault = FaultSpec(id="f", target="actuator", joint="q3", type="bias", magnitude=1.0, onset=0.6)
    rows = {"r.tau3": {"isolates": "actuator", "joints": ["q3"]}}
    out = run_scores(columns, [fault], rows, 1e-3, persistence=0.02, startup=0.1)
    assert out["fault_free_time"] == pytest.approx(0.5)
    assert out["fault_free_alarms"] == 0  # no alarm column: nothing in alarm
    assert out["fault_free_peak_score"] == pytest.approx(0.8)
    assert out["peak_score"] == {"f": pytest.approx(6.0)}
    assert out["detection_score"] == {"f": pytest.approx(6.0)}  # the one residual
    later = run_scores(columns, [], rows, 1e-3, persistence=0.02, startup=0.1, score_from=0.7)
    assert later["fault_free_peak_score"] == pytest.approx(6.0)  # no fault: from 0.7 s


#: (magnitude [N·m], seed, a fixed threshold or None for the calibrated ones): runs
#: missed and detected, with and without false alarms (measured: peak scores 0.87,
#: 1.24, 27.9, 1.75 and 0.89; fault-free peaks 0.62, 0.67, 0.64, 6.9 and 0.56).
CASES = [(0.03, 1, None), (0.06, 2, None), (2.0, 3, None), (0.5, 4, 0.3), (0.5, 5, 0.6)]


@pytest.mark.parametrize(("magnitude", "seed", "threshold"), CASES)
def test_a_run_is_detected_exactly_when_its_peak_score_exceeds_one(magnitude, seed, threshold):
    """Scaling every threshold by λ alarms exactly when λ < peak score: at λ = 1, the
    run's own detection (the threshold detector's persistence counter on MuJoCo data)."""
    overrides = {"duration": 5.0, "faults[0].magnitude": magnitude}
    if threshold is not None:
        overrides["fdi.detector"] = {
            "type": "threshold", "threshold": threshold, "persistence": 0.02, "startup": 1.0
        }  # fmt: skip
    summary = anat_mj.run(SCENARIO, overrides=overrides, seed=seed).summary
    (metrics,) = summary["metrics"].values()
    assert metrics["detected"] == (metrics["peak_score"] > 1.0)
    assert (summary["fault_free_alarms"] == 0) == (summary["fault_free_peak_score"] <= 1.0)
    assert summary["fault_free_alarms"] <= summary["false_alarms"]  # before the onset only
