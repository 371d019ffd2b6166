"""Identification of an isolated sensor fault from the encoder's own readings.

A position sensor fault on a joint whose axis is parallel to gravity (q2–q5 of ANAT) is
observable only through the discontinuity it makes in the reading: the rest of the
arm constrains that joint's *acceleration* through the inertia coupling, so any
estimate built from the other sensors drifts as a double integral (the GOS estimate
of an unread joint, docs/thesis-notes.md). The discontinuity, however, is sharp: the
true position and velocity are continuous, so just before and just after the onset
the reading differs from the truth only by the fault.

:func:`identify_sensor_fault` fits a quadratic in time to the readings before and
after the largest one-tick jump of a window, and compares the two fits at the jump:

- ``offset`` (bias, scale, the first step of a drift): the reading after the jump is
  ``y = g·q + c`` of the continuous truth, with either g = 1 (a bias: c is the jump)
  or c = 0 (a scale: g is the ratio of the values at the jump). Each predicts the slope
  after the jump from the one before (1 or g times it); the slopes' standard errors
  give the odds of one against the other, and where the predictions are 3 standard
  errors apart, the odds beyond 99 : 1 and the likelier one fits the measured slope, it
  is the fault; otherwise the estimate is the correction between them that minimises the
  expected squared error (``p_scale``: the scale's weight);
- ``frozen`` (stuck, constant): the reading stops changing, noise included (its last
  five readings are exactly equal);
- ``erratic`` (noise, garbage): the reading's scatter about its fit grows tenfold.

The result is returned, not stored: the supervisor decides what to do with it.
"""

from __future__ import annotations

from typing import Literal, NamedTuple

import numpy as np

__all__ = ["SensorFaultEstimate", "identify_sensor_fault"]

SensorFaultKind = Literal["offset", "frozen", "erratic", "none"]

#: Growth of the scatter about the fit that makes a reading "erratic".
_ERRATIC_RATIO = 10.0
#: Readings fitted on each side of the jump, at most.
_FIT_TICKS = 60
#: Bias and scale are told apart when the odds of one against the other exceed
#: 99 : 1 (|log odds| > ln 99) ...
_RESOLVED_LOG_ODDS = float(np.log(99.0))
#: ... their predicted slopes differ by this many standard errors, and the likelier
#: one is within as many of the measured slope.
_GAIN_SNR_SEP = 3.0
#: Gains a scale fault is taken to have at most (−50 % to +100 %, as the supervisor's
#: plausible range): a jump that only an implausible scale explains is a bias.
_SCALE_RANGE = (0.5, 2.0)


class SensorFaultEstimate(NamedTuple):
    """One identification of a sensor fault.

    Attributes:
        kind: ``"offset"``, ``"frozen"``, ``"erratic"``, or ``"none"`` (no jump
            stands out of the noise: nothing to identify).
        offset: c of ``y = g·q + c`` [m or rad] (``offset`` only; else 0).
        gain: g of ``y = g·q + c`` [-]. A bias has g = 1, a scale c = 0; where the
            slopes do not tell them apart, ``g = 1 + p_scale·(g_s − 1)`` and
            ``c = (1 − p_scale)·jump`` (g_s the scale that explains the jump): both
            leave the reading continuous at the jump, and the error left is
            ``(1 − p_scale)·(g_s − 1)·(q − q_jump)`` if it was a scale,
            ``p_scale·(g_s − 1)·(q_jump − q)`` if a bias (over g).
        gain_resolved: Whether the slopes tell a bias from a scale (their predictions
            3 standard errors apart, odds beyond 99 : 1 and the likelier within 3
            standard errors of the measured slope; or no scale of −50 % to +100 %
            explains the jump): then the likelier one is taken.
        jump_index: Index in the window of the first reading after the jump.
        jump: The reading's step at the jump, corrected for the motion [m or rad].
        velocity: The reading's slope just before the jump [m/s or rad/s] (the
            joint's velocity, in the reading's coordinates before the fault).
        velocity_now: The reading's slope at the window's last reading [m/s or rad/s],
            from the fit after the jump, in the raw reading's coordinates (the
            joint's velocity now, times g: what the fault's kick of the controller
            made of it since the jump).
        position_now: The fit after the jump at the window's last reading [m or
            rad], raw coordinates (the reading now, without its noise).
        p_scale: Probability of the scale against the bias given the two slopes and
            their standard errors, equal priors (0 where no plausible scale explains
            the jump).
    """

    kind: SensorFaultKind
    offset: float
    gain: float
    gain_resolved: bool
    jump_index: int
    jump: float
    velocity: float = 0.0
    velocity_now: float = 0.0
    position_now: float = 0.0
    p_scale: float = 0.0


def _spread(x: np.ndarray) -> float:
    """Robust standard deviation (1.4826 × median absolute deviation): a few outliers,
    a step's or a spike's, do not move it."""
    return float(1.4826 * np.median(np.abs(x - np.median(x))))


def _fit(t: np.ndarray, y: np.ndarray, degree: int, floor: float) -> tuple[np.ndarray, float]:
    """Least-squares polynomial in t (highest power first) and the standard error of
    its slope at t = 0 (the scatter floored at ``floor``, so that quantised, nearly
    exact readings do not claim infinite precision)."""
    degree = min(degree, t.size - 2)
    if degree < 1:
        return np.polyfit(t, y, 0), np.inf
    vander = np.vander(t, degree + 1)
    coef, *_ = np.linalg.lstsq(vander, y, rcond=None)
    dof = t.size - degree - 1
    scatter = float(np.sqrt(np.sum((y - vander @ coef) ** 2) / dof)) if dof > 0 else 0.0
    cov = np.linalg.pinv(vander.T @ vander) * max(scatter, floor) ** 2
    return coef, float(np.sqrt(cov[degree - 1, degree - 1]))


def identify_sensor_fault(
    y: np.ndarray,
    dt: float,
    *,
    noise_floor: float,
    min_jump: float | None = None,
) -> SensorFaultEstimate:
    """Identify a sensor fault from a window of one joint's readings.

    Args:
        y: (m,) consecutive readings of the joint [m or rad], oldest first; the window
            must hold at least 3 readings on each side of the jump.
        dt: Time between readings [s].
        noise_floor: The encoder's noise standard deviation [m or rad] (frozen and
            erratic are judged against it).
        min_jump: Smallest step [m or rad] that counts as a jump; default 6 × the
            one-tick noise of a difference (6·√2·noise_floor).

    Returns:
        The estimate; ``kind == "none"`` when no jump stands out.
    """
    y = np.asarray(y, dtype=float)
    if y.ndim != 1 or y.size < 8:
        raise ValueError(f"identify_sensor_fault: expected >= 8 readings, got shape {y.shape}")
    floor = max(float(noise_floor), 1e-12)
    min_jump = 6.0 * np.sqrt(2.0) * floor if min_jump is None else float(min_jump)
    d = np.diff(y)
    moving = np.flatnonzero(d != 0.0)
    if d.size - (moving[-1] + 1 if moving.size else 0) >= 5:
        # a reading that repeats exactly has lost its noise: stuck or constant
        jump_index = int(moving[-1] + 1) if moving.size else 0
        return SensorFaultEstimate("frozen", 0.0, 1.0, False, jump_index, 0.0)
    # the jump against the local motion: a step stands out of its two neighbours,
    # smooth motion (even a hard acceleration, q̈·dt² ~ 1e-5 rad) does not; the first
    # step that stands out is the onset (garbage has larger ones later)
    motion = float(np.median(d))  # the arm's own step per reading
    score = np.zeros(d.size)
    score[1:-1] = np.abs(d[1:-1] - 0.5 * (d[:-2] + d[2:]))
    score[:2] = score[-3:] = 0.0  # keep 3 readings on each side
    standing_out = [int(i) for i in np.flatnonzero(score > min_jump)]
    if standing_out:
        # erratic readings (noise, garbage): second differences see the noise, not the
        # motion (q̈·dt² is ~1e-6 rad); after the first step that stands out they grow
        first = standing_out[0]
        onset = first + int(np.argmax(score[first : first + 3])) + 1  # first odd reading
        before, after = np.diff(y[:onset], 2), np.diff(y[onset:], 2)
        erratic = before.size > 2 and after.size > 2  # robust spreads: one step or spike
        if erratic and _spread(after) > _ERRATIC_RATIO * max(_spread(before), floor):
            return SensorFaultEstimate("erratic", 0.0, 1.0, False, onset, float(d[onset - 1]))
    for first in standing_out:  # a step of b scores b, its neighbours b/2: take the peak
        k = first + int(np.argmax(score[first : first + 3]))
        # a step stays; a one-reading spike is two steps that cancel (d_(k−1) + d_k ≈ 0
        # at its falling edge, d_k + d_(k+1) ≈ 0 at its rising edge)
        size = 0.5 * abs(d[k] - motion)
        stays = abs(d[k] + d[k + 1] - 2 * motion) > size if k + 1 < d.size else False
        came = abs(d[k - 1] + d[k] - 2 * motion) > size if k >= 1 else True
        if stays and came:
            break
    else:
        k = int(np.argmax(score))
    jump_index = k + 1
    t = np.arange(y.size) * dt
    t_jump = t[jump_index] - 0.5 * dt  # the onset lies between the two readings
    # local fits: a quadratic holds over tens of ms of a moving arm, not over a window
    first, last = max(0, jump_index - _FIT_TICKS), jump_index + _FIT_TICKS
    post_t = t[jump_index:last] - t_jump
    pre, pre_se = _fit(t[first:jump_index] - t_jump, y[first:jump_index], 2, floor)
    post, post_se = _fit(post_t, y[jump_index:last], 2, floor)
    p_before, p_after = np.polyval(pre, 0.0), np.polyval(post, 0.0)
    jump = float(p_after - p_before)
    step = float(d[k] - 0.5 * (d[k - 1] + d[k + 1]))
    if min(abs(jump), abs(step)) < min_jump or abs(jump - step) > max(0.5 * abs(jump), min_jump):
        # no one-tick step, or the fits disagree with it: curvature and noise, not a fault
        return SensorFaultEstimate("none", 0.0, 1.0, False, jump_index, jump)
    v_before = float(np.polyval(np.polyder(pre), 0.0))
    v_after = float(np.polyval(np.polyder(post), 0.0))
    v_now = float(np.polyval(np.polyder(post), post_t[-1]))
    p_now = float(np.polyval(post, post_t[-1]))
    # bias (y = q + c: the slope is unchanged) or scale (y = g·q: the slope scales by
    # the same g that explains the jump): each predicts the slope after the jump from
    # the one before, and the slopes' standard errors weigh the two (equal priors)
    g_scale = p_after / p_before if abs(p_before) > 10 * floor else 1.0
    plausible = _SCALE_RANGE[0] <= g_scale <= _SCALE_RANGE[1] and g_scale != 1.0
    se_bias = float(np.hypot(post_se, pre_se))
    se_scale = float(np.hypot(post_se, g_scale * pre_se))
    llr = (
        0.5 * ((v_after - v_before) / se_bias) ** 2
        - 0.5 * ((v_after - g_scale * v_before) / se_scale) ** 2
    )
    llr += np.log(se_bias / se_scale)
    p_scale = float(1.0 / (1.0 + np.exp(-np.clip(llr, -50.0, 50.0)))) if plausible else 0.0
    # told apart only when the predictions are apart, the odds decisive and the
    # likelier one fits: two predictions 3 standard errors apart, judged by which is
    # closer, are wrong 7 % of the time; decisive odds between two hypotheses that
    # both miss the slope only say which misses less
    apart = abs(g_scale - 1.0) * abs(v_before) > _GAIN_SNR_SEP * se_bias
    winner_se = se_scale if llr > 0 else se_bias
    winner_miss = v_after - (g_scale * v_before if llr > 0 else v_before)
    fits = abs(winner_miss) <= _GAIN_SNR_SEP * winner_se
    resolved = not plausible or (apart and fits and abs(llr) > _RESOLVED_LOG_ODDS)
    # resolved: the likelier one; not yet: the least expected squared error
    lam = float(p_scale > 0.5) if resolved else p_scale
    gain = float(1.0 + lam * (g_scale - 1.0))
    offset = (1.0 - lam) * jump
    return SensorFaultEstimate(
        "offset", offset, gain, resolved, jump_index, jump, gain * v_before, v_now, p_now, p_scale
    )
