"""Sensor faults, applied inside ``mjcb_sensor`` after the encoder model
(:mod:`anat_mj.plant.encoders`).

At MuJoCo's position stage the ``jointpos`` encoders already hold the true q. The
callback turns them, in place, into the measured y:

    y_h = quantize(q + noise + bias_walk)            the healthy encoder
    y   = fault_N(... fault_1(y_h))                   sensor faults, in definition order

Everything random is drawn once per physics step, keyed by the step index
k = round(t / dt), so calling the callback again at the same time (``mj_forward``)
gives the same y.
"""

from __future__ import annotations

import numpy as np

from anat_mj.faults.profiles import Profile
from anat_mj.faults.spec import FaultSpec

__all__ = ["SensorFault"]


class SensorFault:
    """One sensor fault on encoder ``index``; :meth:`apply` edits y[index] in place.

    Args:
        spec: The definition (type, magnitude, profile).
        index: Channel (joint index).
        dt: Physics timestep [s].
        q_range: (lo, hi) joint range [m or rad], for ``garbage``.
        rng: This fault's own stream (jitter, extra noise, garbage draws).
    """

    def __init__(
        self,
        spec: FaultSpec,
        index: int,
        dt: float,
        q_range: tuple[float, float],
        rng: np.random.Generator,
    ) -> None:
        self.kind = spec.type
        self.index = index
        self.m = spec.magnitude
        self.profile = Profile(spec, rng)
        self._rng = rng
        self._lo, self._hi = q_range
        self._dt = dt
        self._apply = getattr(self, f"_{spec.type}")
        #: The delay's ring of past healthy readings, one slot per physics step (the C
        #: hooks read it in place).
        self.ring = np.zeros(round(self.m / dt) + 2 if self.kind == "delay" else 1)
        self.reset()

    def reset(self) -> None:
        self._hold: float | None = None
        self._k = -1
        #: The present step's draw (noise: a standard normal, garbage: a uniform in range).
        self.draw = 0.0
        #: Whether the present step is at or after the onset (stuck captures there).
        self.started = False
        #: The present step's delay [physics steps], and the first step seen (None: none yet).
        self.lag = 0
        self.k0: int | None = None
        self._kd = 0

    def prepare(self, t: float, k: int) -> float:
        """Evaluate β(t) and draw what step k needs, without touching a reading; returns β.

        Every random draw happens here, in the order of the Python callback, so the C
        hooks (:mod:`anat_mj.plant.native`) that apply the fault read the same numbers.
        """
        beta = self.profile.beta(t)
        kind = self.kind
        if kind == "noise" or kind == "garbage":
            if beta and k != self._k:  # one draw per step: a repeated call reuses it
                self._k = k
                if kind == "noise":
                    self.draw = self._rng.standard_normal()
                else:
                    self.draw = self._rng.uniform(self._lo, self._hi)
        elif kind == "stuck":
            self.started = self.profile.started(t)
        elif kind == "delay":
            if self.k0 is None:
                self.k0 = k
            self.lag = round(self.m * beta / self._dt) if beta else 0
            self._kd = k
        return beta

    def apply(self, t: float, k: int, y: np.ndarray) -> float:
        """Apply the fault at time t [s] (step k) to y; returns β(t)."""
        beta = self.prepare(t, k)
        self._apply(beta, y)
        return beta

    def _bias(self, beta: float, y: np.ndarray) -> None:
        if beta:
            y[self.index] += self.m * beta

    def _scale(self, beta: float, y: np.ndarray) -> None:
        if beta:
            y[self.index] *= 1.0 + self.m * beta

    def _blend(self, beta: float, y: np.ndarray, value: float) -> None:
        if beta == 1.0:
            y[self.index] = value
        elif beta:
            y[self.index] = (1.0 - beta) * y[self.index] + beta * value

    def _stuck(self, beta: float, y: np.ndarray) -> None:
        if self._hold is None and self.started:
            self._hold = float(y[self.index])  # the reading at the onset step
        if self._hold is not None:
            self._blend(beta, y, self._hold)

    def _constant(self, beta: float, y: np.ndarray) -> None:
        self._blend(beta, y, self.m)

    def _noise(self, beta: float, y: np.ndarray) -> None:
        if beta:
            y[self.index] += self.m * beta * self.draw

    def _garbage(self, beta: float, y: np.ndarray) -> None:
        if beta:
            self._blend(beta, y, self.draw)

    def _delay(self, beta: float, y: np.ndarray) -> None:
        ring = self.ring
        size = ring.shape[0]
        k = self._kd
        ring[k % size] = y[self.index]
        if beta:
            y[self.index] = ring[max(k - self.lag, self.k0) % size]
