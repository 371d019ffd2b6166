"""Metrics on hand-built columns with known answers (docs/metrics.md)."""

from __future__ import annotations

import numpy as np
import pytest

from anat_mj.faults import FaultSpec
from anat_mj.record.metrics import run_metrics


def columns(alarm: np.ndarray, beta: np.ndarray, t: np.ndarray) -> dict[str, np.ndarray]:
    n = len(t)
    c = {"t": t, "alarm.r1": alarm, "residual.r1": alarm * 1.0, "fault.f": beta}
    c["q.q1"] = np.zeros(n)
    c["qref.q1"] = np.where(t >= 1.0, 0.1, 0.0)
    c["tau_cmd.q1"] = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)  # ±1 square wave
    return c


def test_detection_isolation_false_alarms_and_rates():
    t = np.arange(0, 4, 0.01)
    beta = (t >= 2.0).astype(float)
    alarm = ((t >= 0.5) & (t < 0.6)) | (t >= 2.25)  # one false alarm, then a detection
    fault = FaultSpec(id="f", target="sensor", joint="q1", type="bias", magnitude=0.1, onset=2.0)
    iso = [{"time": 2.5, "target": "sensor", "joint": "q1"}]
    m = run_metrics(columns(alarm, beta, t), ["q1"], [fault], iso, settling_time=1.0)
    f = m["metrics"]["f"]
    assert f["detected"] is True
    assert f["detection_delay"] == pytest.approx(0.25)
    assert f["isolated_as"] == {"target": "sensor", "joint": "q1"}
    assert f["isolation_correct"] is True
    assert f["isolation_delay"] == pytest.approx(0.5)
    assert f["residuals_fired"] == ["r1"]
    assert m["false_alarms"] == 1
    assert m["faulty_ticks_in_alarm"] == pytest.approx(175 / 200)
    assert m["false_alarm_rate"] == pytest.approx(10 / 200)
    assert m["tracking_rmse"]["q1"] == pytest.approx(0.1)
    assert m["tracking_max_error"]["q1"] == pytest.approx(0.1)
    assert m["chattering"]["q1"] == pytest.approx(2.0)  # a ±1 square wave scores 2A
    assert m["control_effort"]["q1"] == pytest.approx(1.0)


def test_wrong_isolation_and_missed_detection():
    t = np.arange(0, 2, 0.01)
    beta = (t >= 1.0).astype(float)
    fault = FaultSpec(id="f", target="actuator", joint="q1", type="bias", magnitude=1.0, onset=1.0)
    iso = [{"time": 1.2, "target": "sensor", "joint": "q1"}]
    m = run_metrics(columns(np.zeros_like(t, bool), beta, t), ["q1"], [fault], iso, 0.5)
    assert m["metrics"]["f"]["detected"] is False
    assert m["metrics"]["f"]["detection_delay"] is None
    assert m["metrics"]["f"]["isolation_correct"] is False
    assert m["metrics"]["f"]["residuals_fired"] == []
    assert m["faulty_ticks_in_alarm"] == 0.0
