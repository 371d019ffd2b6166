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
        # Delay: ring of past healthy readings, one slot per physics step.
        self._ring = np.zeros(round(self.m / dt) + 2 if self.kind == "delay" else 1)
        self.reset()

    def reset(self) -> None:
        self._hold: float | None = None
        self._k = -1
        self._k0: int | None = None
        self._draw = 0.0

    def apply(self, t: float, k: int, y: np.ndarray) -> float:
        """Apply the fault at time t [s] (step k) to y; returns β(t)."""
        beta = self.profile.beta(t)
        self._apply(t, k, beta, y)
        return beta

    def _bias(self, t: float, k: int, beta: float, y: np.ndarray) -> None:
        if beta:
            y[self.index] += self.m * beta

    def _scale(self, t: float, k: int, beta: float, y: np.ndarray) -> None:
        if beta:
            y[self.index] *= 1.0 + self.m * beta

    def _blend(self, beta: float, y: np.ndarray, value: float) -> None:
        if beta == 1.0:
            y[self.index] = value
        elif beta:
            y[self.index] = (1.0 - beta) * y[self.index] + beta * value

    def _stuck(self, t: float, k: int, beta: float, y: np.ndarray) -> None:
        if self._hold is None and self.profile.started(t):
            self._hold = float(y[self.index])  # the reading at the onset step
        if self._hold is not None:
            self._blend(beta, y, self._hold)

    def _constant(self, t: float, k: int, beta: float, y: np.ndarray) -> None:
        self._blend(beta, y, self.m)

    def _fresh(self, k: int, draw: float) -> float:
        # One draw per step: a repeated call at the same step reuses it.
        if k != self._k:
            self._k, self._draw = k, draw
        return self._draw

    def _noise(self, t: float, k: int, beta: float, y: np.ndarray) -> None:
        if beta:
            z = self._draw if k == self._k else self._fresh(k, self._rng.standard_normal())
            y[self.index] += self.m * beta * z

    def _garbage(self, t: float, k: int, beta: float, y: np.ndarray) -> None:
        if beta:
            u = (
                self._draw
                if k == self._k
                else self._fresh(k, self._rng.uniform(self._lo, self._hi))
            )
            self._blend(beta, y, u)

    def _delay(self, t: float, k: int, beta: float, y: np.ndarray) -> None:
        ring = self._ring
        size = ring.shape[0]
        if self._k0 is None:
            self._k0 = k
        ring[k % size] = y[self.index]
        if beta:
            lag = round(self.m * beta / self._dt)
            y[self.index] = ring[max(k - lag, self._k0) % size]
