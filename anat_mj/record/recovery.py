"""Per-fault tolerance figures from the recorded columns (docs/metrics.md, "Fault
tolerance"): the peak tracking deviation after the onset, the recovery time back into
the error band, the RMSE after recovery and the control effort after the onset.

Everything here is a pure function of the finished columns, the faults (with their
actual onsets) and an optional reference band, so that a caller holding the
fault-free run of the same seed (``anat-mj bench``) can pass that run's band; a single
run uses its own pre-fault band. Like the rest of :mod:`anat_mj.record`, it reads the
ground truth (q, tool) that the stages never see.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from anat_mj.faults import FaultSpec

__all__ = [
    "BAND_FACTOR",
    "FLOOR_SIGMAS",
    "HOLD",
    "band_floor",
    "error_band",
    "fault_recovery",
    "recovery_band",
    "recovery_joints",
    "recovery_metrics",
    "tracking_errors",
]

#: Recovered means back within this multiple of the error band.
BAND_FACTOR = 2.0
#: ... and held there this long [s].
HOLD = 0.5
#: The band is at least this many standard deviations of the encoder's own error
#: (reading − truth): the controller feeds back the reading, so it cannot tell a
#: tracking error inside that spread from none, and a quiet pre-fault window would
#: otherwise give a band no loop can be held to.
FLOOR_SIGMAS = 3.0
_EPS = 1e-12


def tracking_errors(columns: Mapping[str, np.ndarray], joints: Sequence[str]) -> np.ndarray:
    """The tracking error with the true q.

    Returns
    -------
    numpy.ndarray
        (T, n) e = q_ref − q [m or rad], columns in ``joints`` order.
    """
    return np.stack([columns[f"qref.{j}"] - columns[f"q.{j}"] for j in joints], axis=1)


def error_band(
    columns: Mapping[str, np.ndarray], joints: Sequence[str], start: float, stop: float
) -> dict[str, float] | None:
    """The error band of a window: max |q_ref − q| per joint.

    Parameters
    ----------
    columns : mapping
        The recorded columns (``t``, ``q.<joint>``, ``qref.<joint>``).
    joints : sequence of str
        The joints.
    start, stop : float
        The window, start <= t < stop [s].

    Returns
    -------
    dict or None
        Per joint [m or rad]; None when no tick lies in the window.
    """
    t = np.asarray(columns["t"])
    window = (t >= start - _EPS) & (t < stop - _EPS)
    if not window.any():
        return None
    return _per_joint(joints, np.abs(tracking_errors(columns, joints)[window]).max(axis=0))


def band_floor(
    columns: Mapping[str, np.ndarray], joints: Sequence[str], fault_ids: Sequence[str]
) -> dict[str, float]:
    """The band's floor: FLOOR_SIGMAS × std(y − q) over the ticks where no fault is
    active, the encoder's noise and quantization as the recording shows them.

    Parameters
    ----------
    columns : mapping
        The recorded columns (``t``, ``q.<joint>``, ``y.<joint>``, ``fault.<id>``).
    joints : sequence of str
        The joints.
    fault_ids : sequence of str
        The run's faults, whose ``fault.<id>`` profiles mark the faulty ticks.

    Returns
    -------
    dict
        Per joint [m or rad] (3 × 1e-4 rad on a default rotary joint); 0 where the
        readings are not recorded or every tick is faulty.
    """
    healthy = np.ones(len(columns["t"]), bool)
    for fid in fault_ids:
        healthy &= ~(np.asarray(columns[f"fault.{fid}"]) > 0)
    out = {}
    for j in joints:
        if f"y.{j}" not in columns or not healthy.any():
            out[j] = 0.0
            continue
        reading_error = np.asarray(columns[f"y.{j}"])[healthy] - columns[f"q.{j}"][healthy]
        out[j] = FLOOR_SIGMAS * float(np.std(reading_error))
    return out


def _checked_band(band: Mapping[str, float], joints: Sequence[str]) -> dict[str, float]:
    """A caller's reference band, with one finite value >= 0 per joint."""
    missing = [j for j in joints if j not in band]
    if missing:
        raise ValueError(f"band: expected a value for every joint {list(joints)}; no {missing}")
    out = {}
    for j in joints:
        value = band[j]
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if not (number and np.isfinite(value) and value >= 0):
            raise ValueError(f"band.{j}: expected a finite number >= 0 [m or rad], got {value!r}")
        out[j] = float(value)
    return out


def recovery_band(
    columns: Mapping[str, np.ndarray],
    joints: Sequence[str],
    faults: Sequence[FaultSpec],
    settling_time: float,
    band: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """The summary's ``recovery_band`` block: which error band the recovery figures use.

    Parameters
    ----------
    columns : mapping
        The recorded columns.
    joints : sequence of str
        The joints.
    faults : sequence of FaultSpec
        The faults, with their actual onsets [s].
    settling_time : float
        Start of the own band's window [s].
    band : mapping, optional
        A reference band per joint [m or rad] (the fault-free run's).

    Returns
    -------
    dict
        ``source``: ``reference`` when ``band`` is given, else ``pre_fault`` (max |e|
        per joint over [settling_time, first onset): ``start``, ``stop`` [s]),
        ``fault_free`` in a run without faults (over [settling_time, last tick]: the
        band to pass for its faulty twins), None when that window holds no tick;
        ``factor``, ``hold`` [s], ``floor_sigmas``; ``band``, ``floor``
        (:func:`band_floor`) and ``limit`` = factor × max(band, floor) per joint
        [m or rad] (``band`` and ``limit`` None without a band).

    Raises
    ------
    ValueError
        ``band`` lacks a joint or holds a value that is not a finite number >= 0.
    """
    t = np.asarray(columns["t"])
    first_onset = min((f.onset for f in faults), default=None)
    start, stop = float(settling_time), (np.inf if first_onset is None else first_onset)
    if band is not None:
        source, start, stop, values = "reference", None, None, _checked_band(band, joints)
    else:
        values = error_band(columns, joints, start, stop)
        source = None if values is None else ("fault_free" if first_onset is None else "pre_fault")
        if first_onset is None:
            stop = float(t[-1]) if t.size else None
    floor = band_floor(columns, joints, [str(f.id) for f in faults])
    limit = None
    if values is not None:
        limit = {j: BAND_FACTOR * max(values[j], floor[j]) for j in joints}
    return {
        "source": source,
        "start": start,
        "stop": None if stop is None else float(stop),
        "factor": BAND_FACTOR,
        "hold": HOLD,
        "floor_sigmas": FLOOR_SIGMAS,
        "band": values,
        "floor": floor,
        "limit": limit,
    }


def _held_to_end(inside: np.ndarray, ticks: int) -> int | None:
    """Index of the first tick of the last run of True, where that run reaches the
    array's end and is ``ticks`` long or more; else None. A joint that passes through
    the band on its way out (a stuck joint the reference sweeps past, an error that
    grows slowly from the onset) is not recovered: it must come back and stay."""
    if not inside.size or not inside[-1]:
        return None
    out = np.flatnonzero(~inside)
    start = int(out[-1]) + 1 if out.size else 0
    return start if inside.size - start >= ticks else None


def _per_joint(joints: Sequence[str], values: np.ndarray) -> dict[str, float]:
    return {j: float(v) for j, v in zip(joints, values, strict=True)}


def _rms(joints: Sequence[str], x: np.ndarray) -> dict[str, float]:
    return _per_joint(joints, np.sqrt((x**2).mean(axis=0)))


def _hold_ticks(t: np.ndarray) -> int:
    """Ticks in HOLD seconds at the recording's control period (at least 1)."""
    return max(1, round(HOLD / float(np.median(np.diff(t))))) if t.size > 1 else 1


def recovery_joints(fault: FaultSpec, joints: Sequence[str]) -> list[str]:
    """The joints whose error decides a fault's recovery.

    Its own joint, or every joint for a fault on none (a payload). The other joints'
    coupling transients are in ``peak_deviation``; their pre-fault band is measured on
    a window too short for their slow errors (the lift's creep), so they would veto
    recoveries at random.

    Returns
    -------
    list of str
        The joints, in ``joints`` order.
    """
    return [fault.joint] if fault.joint in joints else list(joints)


def _recovery(
    t: np.ndarray,
    e: np.ndarray,
    joints: Sequence[str],
    fault: FaultSpec,
    limit: Mapping[str, float],
    hold: int,
    last: float,
) -> dict[str, Any]:
    """recovery_time, recovery_status and rmse_after_recovery from the window's ticks
    ``t`` [s] and errors ``e`` (T, n); ``hold``: HOLD in ticks; ``last``: the
    recording's last tick [s]."""
    judged = recovery_joints(fault, joints)
    cols = [list(joints).index(j) for j in judged]
    inside = (np.abs(e[:, cols]) <= np.array([limit[j] for j in judged])).all(axis=1)
    k = _held_to_end(inside, hold)
    if k is not None:
        return {
            "recovery_time": float(t[k] - fault.onset),
            "recovery_status": "recovered",
            "rmse_after_recovery": _rms(joints, e[k:]),
        }
    # back in the band at the window's last tick, but not for HOLD: what cut it short
    cut = "fault_ended" if fault.end is not None and last >= fault.end - _EPS else "run_ended"
    status = cut if inside[-1] else "never_recovered"
    return {"recovery_time": None, "recovery_status": status, "rmse_after_recovery": None}


def fault_recovery(
    columns: Mapping[str, np.ndarray],
    joints: Sequence[str],
    fault: FaultSpec,
    limit: Mapping[str, float] | None,
) -> dict[str, Any]:
    """One fault's tolerance figures over its window: the ticks from its onset to its
    end, or to the run's end.

    Parameters
    ----------
    columns : mapping
        The recorded columns (``tau_cmd.*`` and ``tool.*`` where recorded).
    joints : sequence of str
        The joints.
    fault : FaultSpec
        The fault, with its actual onset and end [s].
    limit : mapping or None
        The band's limit per joint [m or rad] (:func:`recovery_band`); None: no band.

    Returns
    -------
    dict
        ``peak_deviation`` (per joint, max |e| [m or rad]); ``tool_peak_deviation``
        (max ‖tool − tool_ref‖ [m], None without tool columns); ``recovery_time``
        (t_k − onset [s] of the first tick k from which |e| stays <= its limit to
        the window's end, that stretch at least HOLD s long, on each of
        :func:`recovery_joints`);
        ``recovery_status`` (``recovered``, ``never_recovered``, ``run_ended``,
        ``fault_ended`` or ``no_band``); ``rmse_after_recovery`` (per joint, from t_k
        to the window's end [m or rad]); ``control_effort`` (per joint, RMS τ_cmd
        over the window [N·m or N]). Figures with no ticks to stand on are None.
    """
    t = np.asarray(columns["t"])
    window = t >= fault.onset - _EPS
    if fault.end is not None:
        window &= t < fault.end - _EPS
    out: dict[str, Any] = {
        "peak_deviation": None,
        "tool_peak_deviation": None,
        "recovery_time": None,
        "recovery_status": "no_band" if limit is None else "run_ended",
        "rmse_after_recovery": None,
        "control_effort": None,
    }
    if not window.any():  # the run ended before the onset
        return out
    e = tracking_errors(columns, joints)[window]
    out["peak_deviation"] = _per_joint(joints, np.abs(e).max(axis=0))
    if "tool.x" in columns:
        d = np.stack([columns[f"tool.{a}"] - columns[f"tool_ref.{a}"] for a in "xyz"], axis=1)
        out["tool_peak_deviation"] = float(np.linalg.norm(d[window], axis=1).max())
    if all(f"tau_cmd.{j}" in columns for j in joints):
        tau = np.stack([columns[f"tau_cmd.{j}"] for j in joints], axis=1)[window]
        out["control_effort"] = _rms(joints, tau)
    if limit is not None:
        hold = _hold_ticks(t)  # from the whole recording: a window may be one tick
        out.update(_recovery(t[window], e, joints, fault, limit, hold, float(t[-1])))
    return out


def recovery_metrics(
    columns: Mapping[str, np.ndarray],
    joints: Sequence[str],
    faults: Sequence[FaultSpec],
    settling_time: float,
    band: Mapping[str, float] | None = None,
) -> dict[str, Any]:
    """A run's band block and each fault's tolerance figures.

    Parameters
    ----------
    columns : mapping
        The run's recorded columns (``t``, ``q.*``, ``qref.*``, ``fault.<id>``;
        ``y.*``, ``tau_cmd.*``, ``tool.*`` where recorded).
    joints : sequence of str
        The joints.
    faults : sequence of FaultSpec
        The faults with their actual onsets and ends [s].
    settling_time : float
        Start of the pre-fault band's window [s].
    band : mapping, optional
        A reference band per joint [m or rad], e.g. the fault-free run's
        ``recovery_band.band`` on the same seed; None: the run's own pre-fault band.

    Returns
    -------
    dict
        ``{"recovery_band": recovery_band(…), "metrics": {fault id:
        fault_recovery(…)}}``.
    """
    block = recovery_band(columns, joints, faults, settling_time, band)
    per_fault = {str(f.id): fault_recovery(columns, joints, f, block["limit"]) for f in faults}
    return {"recovery_band": block, "metrics": per_fault}
