"""Per-fault tolerance figures (anat_mj/record/recovery.py, docs/metrics.md "Fault
tolerance"): on synthetic columns with analytic answers, to the tick, and on MuJoCo
runs of the same seed with and without the supervisor's response."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import anat_mj
from anat_mj.faults import FaultSpec
from anat_mj.record.dictionary import describe
from anat_mj.record.metrics import run_metrics
from anat_mj.record.recovery import fault_recovery, recovery_band, recovery_metrics
from anat_mj.sweeps.worker import metric_columns

ROOT = Path(__file__).resolve().parents[1]
DT = 1e-3
ONSET, SETTLE = 3.0, 2.0
A, TAU = 0.5, 0.2  # the error's step at the onset [rad] and its decay time [s]
HOLD_TICKS = 500  # 0.5 s at DT


def synthetic(n: int, b0: float = 1e-3, sigma: float = 1e-5) -> dict[str, np.ndarray]:
    """q3's error alternates ±b0 before the onset (max |e| = b0 exactly), then steps to
    A and decays as A·exp(−(t − onset)/TAU); q2's error is 0.1 rad from the onset on;
    the readings carry an alternating ±sigma (std sigma); τ_cmd is 1 before, 3 after."""
    t = np.arange(n) * DT
    k = np.arange(n)
    post = t >= ONSET - 1e-12
    e3 = np.where(post, A * np.exp(-(t - ONSET) / TAU), b0 * np.where(k % 2, 1.0, -1.0))
    e2 = np.where(post, 0.1, 0.0)
    c = {"t": t, "fault.f": post.astype(float)}
    for j, e in (("q2", e2), ("q3", e3)):
        c[f"qref.{j}"] = np.zeros(n)
        c[f"q.{j}"] = -e
        c[f"y.{j}"] = -e + sigma * np.where(k % 2, 1.0, -1.0)
        c[f"tau_cmd.{j}"] = np.where(post, 3.0, 1.0)
    return c


def crossing_tick(limit: float) -> int:
    """Ticks after the onset of the first tick with A·exp(−s/TAU) <= limit."""
    ticks = TAU * math.log(A / limit) / DT
    assert abs(ticks - round(ticks)) > 0.01  # not on a tick: the answer is unambiguous
    return math.ceil(ticks)


FAULT = FaultSpec(id="f", target="actuator", joint="q3", type="bias", magnitude=2.0, onset=ONSET)
JOINTS = ["q2", "q3"]


def figures(c, fault=FAULT, band=None, settling=SETTLE):
    out = recovery_metrics(c, JOINTS, [fault], settling, band)
    return out["recovery_band"], out["metrics"][str(fault.id)]


def test_recovery_time_is_the_analytic_crossing_to_the_tick():
    c = synthetic(10_000)
    block, m = figures(c)
    assert block["source"] == "pre_fault" and (block["start"], block["stop"]) == (SETTLE, ONSET)
    assert block["band"]["q3"] == pytest.approx(1e-3, abs=1e-15)
    assert block["floor"]["q3"] == pytest.approx(3e-5, rel=1e-9)  # 3 × std(y − q)
    assert block["limit"]["q3"] == pytest.approx(2e-3, abs=1e-15)
    k = crossing_tick(2e-3)  # 0.2 · ln(250) = 1.10433 s → tick 1105
    assert k == 1105
    assert m["recovery_status"] == "recovered"
    assert m["recovery_time"] == c["t"][3000 + k] - ONSET
    # q2 never comes back, but a q3 fault's recovery is judged on q3
    assert m["peak_deviation"] == {"q2": pytest.approx(0.1), "q3": pytest.approx(A)}
    post = c["t"][3000 + k :]
    e3 = A * np.exp(-(post - ONSET) / TAU)
    assert m["rmse_after_recovery"]["q3"] == pytest.approx(np.sqrt(np.mean(e3**2)), rel=1e-12)
    assert m["control_effort"] == {"q2": pytest.approx(3.0), "q3": pytest.approx(3.0)}
    assert m["tool_peak_deviation"] is None


def test_the_tool_peak_is_the_largest_distance_after_the_onset():
    c = synthetic(5000)
    t = c["t"]
    for a in "xyz":
        c[f"tool_ref.{a}"] = np.zeros(t.size)
        c[f"tool.{a}"] = np.zeros(t.size)
    c["tool.x"][2500], c["tool.y"][2500] = 3.0, 4.0  # 5 m before the onset: not counted
    c["tool.x"][3200], c["tool.z"][3200] = 0.3, 0.4  # 0.5 m after it
    assert figures(c)[1]["tool_peak_deviation"] == pytest.approx(0.5)


def test_the_hold_must_be_complete_before_the_run_ends():
    k = crossing_tick(2e-3)
    _, exact = figures(synthetic(3000 + k + HOLD_TICKS))  # the hold's last tick is the last
    assert exact["recovery_status"] == "recovered"
    _, short = figures(synthetic(3000 + k + HOLD_TICKS - 1))
    assert short["recovery_status"] == "run_ended" and short["recovery_time"] is None
    assert short["rmse_after_recovery"] is None
    _, none = figures(synthetic(2000 + 1), settling=0.0)  # ends before the onset
    assert none["recovery_status"] == "run_ended" and none["peak_deviation"] is None


def test_a_blip_out_of_the_band_restarts_the_hold():
    c = synthetic(10_000)
    k = crossing_tick(2e-3)
    blip = 3000 + k + 300
    c["q.q3"][blip] = 0.01  # out of the band for one tick, 0.3 s into the hold
    _, m = figures(c)
    assert m["recovery_time"] == c["t"][blip + 1] - ONSET


def test_an_error_that_leaves_the_band_after_a_held_stretch_has_not_recovered():
    """Recovered means back in the band for good: a joint that stays inside for the
    first 0.5 s after the onset (its error still small) and then drifts out, as a
    stuck joint does while its reference moves away, is never recovered; a late
    excursion out and back restarts the recovery at the return."""
    c = synthetic(10_000)
    t = c["t"]
    drift = np.where(t >= ONSET, 1e-3 * (t - ONSET) ** 2, 0.0)  # inside until ~1.4 s
    c["q.q3"] = np.where(t >= ONSET, -drift, c["q.q3"])
    c["y.q3"] = c["q.q3"] + 1e-5 * np.where(np.arange(t.size) % 2, 1.0, -1.0)
    _, m = figures(c)
    assert m["recovery_status"] == "never_recovered" and m["recovery_time"] is None
    c = synthetic(10_000)
    k = crossing_tick(2e-3)
    late = 3000 + k + 2000  # out of the band 2 s after it came back, for one tick
    c["q.q3"][late] = 0.01
    _, m = figures(c)
    assert m["recovery_time"] == c["t"][late + 1] - ONSET


def test_the_fault_end_closes_the_window():
    k = crossing_tick(2e-3)
    end = ONSET + (k + HOLD_TICKS - 1) * DT - DT / 2  # one tick short of the hold
    fault = FAULT.model_copy(update={"end": end})
    _, m = figures(synthetic(10_000), fault=fault)
    assert m["recovery_status"] == "fault_ended"
    c = synthetic(10_000)
    c["q.q3"][3000::400] = 1.0  # a blip every 0.4 s: never held for 0.5 s
    _, blips = figures(c)
    assert blips["recovery_status"] == "run_ended"  # in the band at the last tick
    c["q.q3"][-1] = 1.0
    _, never = figures(c)
    assert never["recovery_status"] == "never_recovered" and never["recovery_time"] is None


def test_the_floor_keeps_a_zero_band_reachable():
    c = synthetic(10_000, b0=0.0, sigma=1e-4)  # no pre-fault error at all
    block, m = figures(c)
    assert block["band"]["q3"] == 0.0
    assert block["floor"]["q3"] == pytest.approx(3e-4, rel=1e-9)
    assert block["limit"]["q3"] == pytest.approx(6e-4, rel=1e-9)
    assert m["recovery_time"] == c["t"][3000 + crossing_tick(6e-4)] - ONSET


def test_a_reference_band_replaces_the_pre_fault_one():
    c = synthetic(10_000)
    block, m = figures(c, band={"q2": 0.5, "q3": 4e-3})
    assert block["source"] == "reference" and block["start"] is None
    assert block["limit"] == {"q2": 1.0, "q3": 8e-3}
    assert m["recovery_time"] == c["t"][3000 + crossing_tick(8e-3)] - ONSET
    for bad, key in (({"q3": 1e-3}, "every joint"), ({"q2": 1.0, "q3": math.nan}, "band.q3")):
        with pytest.raises(ValueError, match=key):
            recovery_band(c, JOINTS, [FAULT], SETTLE, bad)


def test_no_pre_fault_window_no_band_and_a_payload_is_judged_on_every_joint():
    c = synthetic(10_000)
    block, m = figures(c, settling=ONSET + 1.0)
    assert block["source"] is None and block["limit"] is None
    assert m["recovery_status"] == "no_band" and m["peak_deviation"]["q3"] == pytest.approx(A)
    payload = FaultSpec(id="f", target="component", type="payload", magnitude=1.0, onset=ONSET)
    _, m = figures(c, fault=payload)
    assert m["recovery_status"] == "never_recovered"  # q2 stays 0.1 rad off


def test_run_metrics_merges_the_figures_and_the_band_parameter():
    c = synthetic(10_000)
    c["alarm.r1"] = np.zeros(len(c["t"]), bool)
    m = run_metrics(c, JOINTS, [FAULT], [], SETTLE, band={"q2": 0.5, "q3": 4e-3})
    assert m["recovery_band"]["source"] == "reference"
    assert m["metrics"]["f"]["detected"] is False  # the detection figures are still there
    direct = fault_recovery(c, JOINTS, FAULT, m["recovery_band"]["limit"])
    assert {k: m["metrics"]["f"][k] for k in direct} == direct


# --- MuJoCo ------------------------------------------------------------------------

ACTUATOR = ROOT / "scenarios" / "tolerance" / "actuator_bias_computed_torque.yaml"
SENSOR = ROOT / "scenarios" / "tolerance" / "sensor_bias_computed_torque.yaml"
NONE = {"supervisor.response": "none"}


def _post_onset_peak(result, onset: float) -> dict[str, float]:
    c = result.columns
    keep = c["t"] >= onset
    return {
        j: float(np.abs(c[f"qref.{j}"] - c[f"q.{j}"])[keep].max()) for j in result.summary.joints
    }


@pytest.fixture(scope="module")
def actuator_runs():
    """Issue 25's case: 2 N·m on q3 at 3 s, computed torque, f̂ compensation / none /
    fault-free, seed 0."""
    return {
        name: anat_mj.run(ACTUATOR, overrides=ov)
        for name, ov in (("auto", {}), ("none", NONE), ("free", {"faults": []}))
    }


@pytest.mark.slow
def test_compensation_lowers_the_peak_and_the_peak_is_the_columns_max(actuator_runs):
    auto, none = actuator_runs["auto"], actuator_runs["none"]
    assert auto.summary["tracking_rmse_post_fault"]["q3"] == pytest.approx(0.0888, abs=5e-4)
    assert none.summary["tracking_rmse_post_fault"]["q3"] == pytest.approx(0.639, abs=5e-4)
    peaks = {}
    for name, r in (("auto", auto), ("none", none)):
        m = r.summary["metrics"]["actuator_bias_q3"]
        assert m["peak_deviation"] == _post_onset_peak(r, 3.0)
        peaks[name] = m["peak_deviation"]["q3"]
        outcome = r.summary.fault("actuator_bias_q3")
        assert outcome.peak_deviation == m["peak_deviation"]
        assert outcome.recovery_status == m["recovery_status"]
    assert peaks["auto"] < peaks["none"]
    # f̂'s ripple keeps q3 above 2× the fault-free band (docs/metrics.md): measured,
    # not assumed: the tightest |e| held for 0.5 s after the onset is above the limit
    ref = actuator_runs["free"].summary["recovery_band"]
    assert ref["source"] == "fault_free"
    faults = [FaultSpec(**f) for f in auto.summary["faults"]]
    for r in (auto, none):
        m = recovery_metrics(r.columns, r.summary.joints, faults, 2.0, band=ref["band"])
        status = m["metrics"]["actuator_bias_q3"]["recovery_status"]
        e = np.abs(r.columns["qref.q3"] - r.columns["q.q3"])[r.columns["t"] >= 3.0]
        held = np.lib.stride_tricks.sliding_window_view(e, HOLD_TICKS).max(axis=1).min()
        limit = m["recovery_band"]["limit"]["q3"]
        assert (status == "recovered") == (held <= limit)
    assert none.summary["metrics"]["actuator_bias_q3"]["recovery_time"] is None


@pytest.mark.slow
def test_a_corrected_sensor_bias_recovers_and_the_uncorrected_one_does_not():
    auto, none = anat_mj.run(SENSOR), anat_mj.run(SENSOR, overrides=NONE)
    a, n = (r.summary["metrics"]["bias_q3"] for r in (auto, none))
    assert a["recovery_status"] == "recovered" and a["recovery_time"] is not None
    assert n["recovery_status"] == "never_recovered" and n["recovery_time"] is None
    assert a["peak_deviation"]["q3"] <= n["peak_deviation"]["q3"]
    assert a["peak_deviation"] == _post_onset_peak(auto, 5.0)
    # the limit held from the recovery on, tick by tick (the brute-force reading)
    limit = auto.summary["recovery_band"]["limit"]["q3"]
    c = auto.columns
    k = int(np.flatnonzero(c["t"] >= 5.0 + a["recovery_time"] - 1e-12)[0])
    assert (np.abs(c["qref.q3"] - c["q.q3"])[k : k + HOLD_TICKS] <= limit).all()
    # every key a sweep row gets from these summaries has a data-dictionary entry
    row = metric_columns(auto.summary.to_dict())
    assert "fault0.recovery_time" in row and "recovery_band.limit.q3" in row
    missing = [key for key in row if describe(key, "results") is None]
    assert not missing, missing
