"""Run metrics from the recorded columns; each is defined in docs/metrics.md.

Everything here reads the finished columns (ground truth included): metrics are
the recorder's side of the information wall, never seen by a stage.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from anat_mj.faults import FaultSpec
from anat_mj.record.recovery import recovery_metrics

__all__ = [
    "any_alarm",
    "control_metrics",
    "false_alarm_count",
    "fault_activity",
    "fault_metrics",
    "run_metrics",
    "sample_rates",
    "signature_residuals",
    "tracking_metrics",
]


def _first_at_or_after(times: np.ndarray, mask: np.ndarray, t0: float) -> float | None:
    hits = np.flatnonzero(mask & (times >= t0 - 1e-12))
    return float(times[hits[0]]) if hits.size else None


def any_alarm(columns: Mapping[str, np.ndarray]) -> np.ndarray:
    """(T,) bool: some residual is in alarm at that tick."""
    alarms = [np.asarray(v, bool) for k, v in columns.items() if k.startswith("alarm.")]
    if not alarms:
        return np.zeros(len(columns["t"]), bool)
    return np.logical_or.reduce(alarms)


def fault_activity(columns: Mapping[str, np.ndarray], fault_ids: Sequence[str]) -> np.ndarray:
    """(T,) bool: some fault's profile is non-zero at that tick."""
    active = np.zeros(len(columns["t"]), bool)
    for fid in fault_ids:
        active |= np.asarray(columns[f"fault.{fid}"]) > 0
    return active


def signature_residuals(
    fault: FaultSpec, residuals: Sequence[str], rows: Mapping[str, Mapping[str, Any]] | None
) -> list[str]:
    """The residuals in the fault's signature row: those of a bank that isolates the
    fault's target and fire for its joint. Component faults (and runs whose rows are
    unknown) count every residual."""
    if rows is None or fault.target == "component":
        return list(residuals)
    return [
        r
        for r in residuals
        if rows[r]["isolates"] == fault.target and fault.joint in rows[r]["joints"]
    ]


def _rising(alarm: np.ndarray) -> np.ndarray:
    return alarm & ~np.r_[False, alarm[:-1]]


#: After a fault's ``end``, its own residuals may still be settling: an isolation this
#: long after the end is still credited to it [s].
END_GRACE = 1.0


def _same_fault(a: FaultSpec, target: str, joint: str | None) -> bool:
    return a.target == target and a.joint == joint


def _attributed_isolation(
    fault: FaultSpec,
    faults: Sequence[FaultSpec],
    isolations: Sequence[Mapping[str, Any]],
    next_onset: float,
) -> Mapping[str, Any] | None:
    """The first isolation after the onset that names the fault, before a later fault
    on the same target and joint starts (and within END_GRACE of its end); else the
    first isolation before the next fault's onset that names no other fault (a wrong
    isolation of this one)."""
    same = [f.onset for f in faults if _same_fault(f, fault.target, fault.joint)]
    upper = min((onset for onset in same if onset > fault.onset + 1e-12), default=np.inf)
    if fault.end is not None:
        upper = min(upper, fault.end + END_GRACE)
    after = [e for e in isolations if fault.onset - 1e-12 <= e["time"] < upper]
    for e in after:
        if _same_fault(fault, e["target"], e["joint"]):
            return e

    def names_another(e: Mapping[str, Any]) -> bool:
        return any(
            f is not fault
            and f.onset <= e["time"] + 1e-12
            and _same_fault(f, e["target"], e["joint"])
            for f in faults
        )

    return next((e for e in after if e["time"] < next_onset and not names_another(e)), None)


def _detection_window_end(
    fault: FaultSpec, faults: Sequence[FaultSpec], own: set[str], rows: Mapping[str, set[str]]
) -> float:
    """A fault's detection is searched up to its end, and up to the onset of a later
    fault that shares a residual of its signature row (that alarm may be the other's)."""
    upper = np.inf if fault.end is None else fault.end
    for other in faults:
        if other.onset > fault.onset + 1e-12 and own & rows[str(other.id)]:
            upper = min(upper, other.onset)
    return upper


def fault_metrics(
    columns: Mapping[str, np.ndarray],
    faults: Sequence[FaultSpec],
    isolations: Sequence[Mapping[str, Any]],
    residual_rows: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, dict[str, Any]]:
    """Per fault id: detected, detection_delay, isolated_as, isolation_correct,
    isolation_delay, and residuals_fired (the residuals in alarm at some tick while
    the fault is on: the fault's row of the measured signature table). Delays in
    seconds from the fault's onset.

    A detection is credited to a fault only by an alarm that *rises* at or after its
    onset, before its end and before a later fault sharing the residual starts, on a
    residual of its signature row (:func:`signature_residuals`): an alarm still on from
    an earlier fault, one that belongs to a later fault, or one of a bank that does not
    isolate this kind of fault detects nothing. ``residual_rows`` maps each residual to
    the ``isolates`` target and the ``joints`` of its bank's signature row (the
    summary's ``residual_signatures``)."""
    t = np.asarray(columns["t"])
    residuals = [k.removeprefix("alarm.") for k in columns if k.startswith("alarm.")]
    onsets = sorted(f.onset for f in faults)
    rows = {str(f.id): set(signature_residuals(f, residuals, residual_rows)) for f in faults}
    out: dict[str, dict[str, Any]] = {}
    for fault in faults:
        window = t >= fault.onset - 1e-12
        if fault.end is not None:
            window &= t < fault.end
        fired = [r for r in residuals if np.asarray(columns[f"alarm.{r}"], bool)[window].any()]
        own = rows[str(fault.id)]
        rising = np.zeros(t.size, bool)
        for r in own:
            rising |= _rising(np.asarray(columns[f"alarm.{r}"], bool))
        rising &= t < _detection_window_end(fault, faults, own, rows) - 1e-12
        first = _first_at_or_after(t, rising, fault.onset)
        next_onset = min((o for o in onsets if o > fault.onset + 1e-12), default=np.inf)
        iso = _attributed_isolation(fault, faults, isolations, next_onset)
        isolated_as = None if iso is None else {"target": iso["target"], "joint": iso["joint"]}
        correct = None if iso is None else _same_fault(fault, iso["target"], iso["joint"])
        out[str(fault.id)] = {
            "detected": first is not None,
            "detection_delay": None if first is None else first - fault.onset,
            "isolated_as": isolated_as,
            "isolation_correct": correct,
            "isolation_delay": None if iso is None else iso["time"] - fault.onset,
            "residuals_fired": fired,
        }
    return out


def false_alarm_count(columns: Mapping[str, np.ndarray], fault_ids: Sequence[str]) -> int:
    """Alarm onsets (rising edges of 'some residual in alarm') while no fault is active."""
    rising = _rising(any_alarm(columns))
    return int(np.count_nonzero(rising & ~fault_activity(columns, fault_ids)))


def sample_rates(
    columns: Mapping[str, np.ndarray], fault_ids: Sequence[str]
) -> dict[str, float | None]:
    """DX-style sample-based rates: the share of faulty ticks in alarm (true
    detection rate) and of fault-free ticks in alarm (false alarm rate)."""
    alarm = any_alarm(columns)
    active = fault_activity(columns, fault_ids)
    tdr = float(alarm[active].mean()) if active.any() else None
    far = float(alarm[~active].mean()) if (~active).any() else None
    return {"faulty_ticks_in_alarm": tdr, "false_alarm_rate": far}


def _per_joint(joints: Sequence[str], values: np.ndarray) -> dict[str, float]:
    return {j: float(v) for j, v in zip(joints, values, strict=True)}


def _rms(joints: Sequence[str], x: np.ndarray) -> dict[str, float]:
    """Per joint, the RMS of the columns of x (T, n)."""
    return _per_joint(joints, np.sqrt((x**2).mean(axis=0)))


def tracking_metrics(
    columns: Mapping[str, np.ndarray],
    joints: Sequence[str],
    settling_time: float,
    first_onset: float | None,
) -> dict[str, dict[str, float] | None]:
    """Tracking error e = q_ref − q (true q), per joint, after ``settling_time``:
    RMSE and max |e| over the run, and RMSE before/after the first fault's onset."""
    t = np.asarray(columns["t"])
    err = np.stack([columns[f"qref.{j}"] - columns[f"q.{j}"] for j in joints], axis=1)
    window = t >= settling_time
    result: dict[str, dict[str, float] | None] = {
        "tracking_rmse": None,
        "tracking_max_error": None,
        "tracking_rmse_pre_fault": None,
        "tracking_rmse_post_fault": None,
    }
    if not window.any():
        return result
    e = err[window]
    result["tracking_rmse"] = _rms(joints, e)
    result["tracking_max_error"] = _per_joint(joints, np.abs(e).max(axis=0))
    if first_onset is not None:
        pre = window & (t < first_onset)
        post = t >= first_onset
        if pre.any():
            result["tracking_rmse_pre_fault"] = _rms(joints, err[pre])
        if post.any():
            result["tracking_rmse_post_fault"] = _rms(joints, err[post])
    return result


def control_metrics(
    columns: Mapping[str, np.ndarray], joints: Sequence[str], settling_time: float
) -> dict[str, dict[str, float] | None]:
    """Chattering index: mean |τ_cmd[k] − τ_cmd[k−1]| per tick [N·m or N], and the
    control effort, RMS τ_cmd, per joint, after ``settling_time``."""
    t = np.asarray(columns["t"])
    window = t >= settling_time
    if window.sum() < 2:
        return {"chattering": None, "control_effort": None}
    tau = np.stack([columns[f"tau_cmd.{j}"] for j in joints], axis=1)[window]
    chatter = np.abs(np.diff(tau, axis=0)).mean(axis=0)
    return {"chattering": _per_joint(joints, chatter), "control_effort": _rms(joints, tau)}


def run_metrics(
    columns: Mapping[str, np.ndarray],
    joints: Sequence[str],
    faults: Sequence[FaultSpec],
    isolations: Sequence[Mapping[str, Any]],
    settling_time: float,
    residual_rows: Mapping[str, Mapping[str, Any]] | None = None,
    band: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """Every metric of a run, as written under summary.json's keys.

    ``band`` is the reference error band per joint [m or rad] of the recovery figures
    (the fault-free run's on the same seed); None: the run's own pre-fault band
    (:func:`anat_mj.record.recovery.recovery_band`)."""
    ids = [str(f.id) for f in faults]
    first_onset = min((f.onset for f in faults), default=None)
    per_fault = fault_metrics(columns, faults, isolations, residual_rows)
    tolerance = recovery_metrics(columns, joints, faults, settling_time, band)
    for fid, figures in tolerance["metrics"].items():
        per_fault[fid].update(figures)
    out: dict[str, Any] = {"metrics": per_fault, "recovery_band": tolerance["recovery_band"]}
    out["false_alarms"] = false_alarm_count(columns, ids)
    out.update(sample_rates(columns, ids))
    out.update(tracking_metrics(columns, joints, settling_time, first_onset))
    out.update(control_metrics(columns, joints, settling_time))
    return out
