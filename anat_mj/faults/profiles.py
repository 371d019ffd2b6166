"""Time profiles β(t) ∈ [0, 1] that scale each fault's effect (thesis §2.3.2, eq. 4.7).

β is a pure function of time and the profile's own record (the intermittent
jitter drawn so far), so MuJoCo may call the callbacks that evaluate it any number of
times per step.
"""

from __future__ import annotations

import math

import numpy as np

from anat_mj.faults.spec import FaultSpec

__all__ = ["Profile"]

#: Times within this much of an onset/end/edge count as reached [s]. MuJoCo's
#: ``d.time`` is a running sum of timesteps, so step k sits at k·dt only to ~1e-13 s.
TIME_TOL = 1e-9


class Profile:
    """β(t) of one fault.

    Args:
        spec: The fault (profile name and parameters, onset, end).
        rng: Generator for the intermittent phase jitter (unused otherwise).

    Shapes, with s = t − onset (β = 0 for t < onset and for t >= end):
        abrupt: 1.
        incipient: 1 − exp(−rate·s) (eq. 4.7).
        ramp: min(1, s / ramp_time).
        intermittent: 1 inside the on-window of each period, else 0. Cycle c covers
            [onset + c·period, onset + (c+1)·period); its on-window starts at a jitter
            φ_c ~ U(0, (1 − duty)·period) (φ_0 = 0: the fault appears at onset) and
            lasts duty·period, so every period holds exactly its duty.
    """

    def __init__(self, spec: FaultSpec, rng: np.random.Generator) -> None:
        self.kind = spec.profile
        #: As defined: a start (stop) trigger leaves the onset (end) at +inf until it fires.
        self._window = (
            math.inf if spec.onset is None else spec.onset,
            math.inf if spec.end is None else spec.end,
        )
        self.onset, self.end = self._window
        self.rate = spec.rate or 0.0
        self.ramp_time = spec.ramp_time or 0.0
        self.period = spec.period or 0.0
        self.duty = spec.duty or 0.0
        self._rng = rng
        self._jitter: list[float] = [0.0]
        self.beta = getattr(self, f"_{self.kind}")

    def rearm(self) -> None:
        """Back to the window as defined (a new run: no trigger has fired)."""
        self.onset, self.end = self._window

    def started(self, t: float) -> bool:
        """Whether t [s] is at or after the onset."""
        return t >= self.onset - TIME_TOL

    def steady_until(self, t: float) -> float:
        """A time [s] before which β keeps the value β(t): β(t') = β(t) for every
        t' in [t, steady_until(t)) (an empty interval where it may change at once).

        β is 0 before the onset and after the end, whatever the profile, and 1 over an
        abrupt fault's whole window; inside the window of the other profiles it moves
        (the intermittent jitter is also drawn there, cycle by cycle), so no interval
        is claimed. The plant uses this to skip re-evaluating what cannot change.
        """
        if t < self.onset - TIME_TOL:
            return self.onset - TIME_TOL
        if t >= self.end - TIME_TOL:
            return math.inf
        return self.end - TIME_TOL if self.kind == "abrupt" else t

    def _live(self, t: float) -> bool:
        return self.onset - TIME_TOL <= t < self.end - TIME_TOL

    def _abrupt(self, t: float) -> float:
        return 1.0 if self._live(t) else 0.0

    def _incipient(self, t: float) -> float:
        return 1.0 - math.exp(-self.rate * max(t - self.onset, 0.0)) if self._live(t) else 0.0

    def _ramp(self, t: float) -> float:
        return min(1.0, max(t - self.onset, 0.0) / self.ramp_time) if self._live(t) else 0.0

    def _intermittent(self, t: float) -> float:
        if not self._live(t):
            return 0.0
        s = t - self.onset
        cycle = max(math.floor((s + TIME_TOL) / self.period), 0)
        phase = s - cycle * self.period
        start = self._phase(cycle)
        on = start - TIME_TOL <= phase < start + self.duty * self.period - TIME_TOL
        return 1.0 if on else 0.0

    def _phase(self, cycle: int) -> float:
        # Draw jitter cycle by cycle, in order, so φ_c depends only on c and the seed.
        span = (1.0 - self.duty) * self.period
        while len(self._jitter) <= cycle:
            self._jitter.append(float(self._rng.random()) * span)
        return self._jitter[cycle]
