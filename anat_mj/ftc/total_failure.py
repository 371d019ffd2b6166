"""The evidence and the test for a total actuator failure (floating or stuck).

The supervisor asks it after an actuator isolation, in task-space runs where a braked
joint's task can be carried by the others (docs/task.md, "Total failure"). Everything
it reads is on the controller's side: the commanded torque, the f̂ estimate and the
tracking error of the feedback.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["TOTAL_DELAY", "ActuationMonitor", "TotalFailureTest"]

#: Delivered/commanded torque gain below which an actuator is taken as totally failed
#: (floating or stuck), the least command variation (std) [N or N·m] the fit needs, and
#: the fit's window [s] (ActuationMonitor.test).
TOTAL_GAIN = 0.35
TOTAL_EXCITATION = 0.02
TOTAL_EXCITATION_SHARE = 0.25
TOTAL_WINDOW = 0.3
#: Delay of the total-failure test after the actuator decision [s].
TOTAL_DELAY = 0.1
#: Growth of the joint's tracking error over TOTAL_GROWTH_SPAN [s] that says the loop
#: cannot hold it, and the error's least size (times the encoder noise).
TOTAL_ERROR_GROWTH = 1.6
TOTAL_GROWTH_SPAN = 0.1
TOTAL_ERROR_FLOOR = 20.0
#: Seconds of history kept (at least the longest window above).
HISTORY = 0.4


class TotalFailureTest(NamedTuple):
    """One total-failure test of a joint's actuator.

    Attributes:
        total: Both signs seen: the tracking error keeps growing and the delivered
            torque does not follow the command.
        gain: a of delivered ≈ a·command + b [-] (NaN without enough excitation).
        command_std: Std of the (lagged) command over the window [N or N·m].
        error_growth: RMS tracking error now over its RMS one span earlier [-].
    """

    total: bool
    gain: float
    command_std: float
    error_growth: float


class ActuationMonitor:
    """A ring of the last ticks' lagged command, delivered-torque estimate and tracking
    error, per joint, and the test on it.

    Args:
        n: Number of joints.
        dt: Control period [s].
        noise_floor: (n,) encoder noise std [m or rad].
        lag: Time constant [s] of the f̂ source's response to a fault, scalar or per
            joint: the command goes through the same first-order lag before it is
            compared with f̂.
    """

    def __init__(
        self, n: int, dt: float, noise_floor: np.ndarray, lag: float | np.ndarray = 0.1
    ) -> None:
        self.dt = dt
        self.noise_floor = np.asarray(noise_floor, float)
        self._H = max(16, math.ceil(HISTORY / dt))
        self._hist = np.zeros((self._H, 3, n))
        self._k = 0
        self._lagged = np.zeros(n)
        self._step = np.zeros(n)
        lag = np.broadcast_to(np.asarray(lag, float), (n,))
        self._lag_gain = 1.0 - np.exp(-dt / lag)

    def observe(
        self, tau_cmd: np.ndarray, fhat: np.ndarray, q_ref: np.ndarray, q_feedback: np.ndarray
    ) -> None:
        """Keep one tick: the command applied over the last step and f̂ [N or N·m], and
        the tracking error q_ref − q_feedback [m or rad]."""
        lagged = self._lagged
        np.subtract(tau_cmd, lagged, out=self._step)  # no temporaries per tick
        self._step *= self._lag_gain
        lagged += self._step
        slot = self._hist[self._k % self._H]
        slot[0] = lagged
        np.add(lagged, fhat, out=slot[1])
        np.subtract(q_ref, q_feedback, out=slot[2])
        self._k += 1

    def test(self, j: int, magnitude: float | None) -> TotalFailureTest:
        """Whether the actuator of joint ``j`` no longer responds to its command.

        Two signs, both needed (docs/task.md, "Total failure"):

        - **The loop cannot hold the joint.** A working actuator, biased or weakened,
          lets the controller bound the tracking error (it settles at about the fault
          over the loop's stiffness); on a floating or stuck one the error keeps
          growing: its RMS over the last half ``TOTAL_GROWTH_SPAN`` is at least
          ``TOTAL_ERROR_GROWTH`` times its RMS over the same width
          ``TOTAL_GROWTH_SPAN`` earlier, and above ``TOTAL_ERROR_FLOOR`` times the
          encoder noise.
        - **The delivered torque does not follow the command.** Over the last
          ``TOTAL_WINDOW`` seconds the delivered torque, estimated as τ̃_cmd + f̂
          (τ̃_cmd: the command through the f̂ source's lag), is fitted as a·τ̃_cmd + b:
          a ≈ the effectiveness for a working actuator (1, or 1 − m for a loss m), a ≈ 0
          for a floating (τ = 0) or stuck (τ = τ_s) one. Needs a < ``TOTAL_GAIN`` with
          the command varying by at least ``TOTAL_EXCITATION`` (std) and
          ``TOTAL_EXCITATION_SHARE`` of the isolated ``magnitude``.

        Returns:
            The verdict, a, the command's std [N or N·m] and the error's growth
            |e(t)| / |e(t − span)|.
        """
        m = min(self._k, self._H, max(2, round(TOTAL_WINDOW / self.dt)))
        rows = np.arange(self._k - m, self._k) % self._H
        cmd = self._hist[rows, 0, j]
        delivered = self._hist[rows, 1, j]
        span = min(round(TOTAL_GROWTH_SPAN / self.dt), m // 2)
        width = max(1, span // 2)
        error = self._hist[rows, 2, j]
        now = float(np.sqrt(np.mean(error[-width:] ** 2)))
        before = float(np.sqrt(np.mean(error[-span - width : -span] ** 2)))
        growth = now / before if before > 0 else math.inf
        growing = now > TOTAL_ERROR_FLOOR * self.noise_floor[j] and growth >= TOTAL_ERROR_GROWTH
        spread = float(np.std(cmd))
        floor = TOTAL_EXCITATION_SHARE * abs(magnitude) if magnitude is not None else 0.0
        if spread < max(TOTAL_EXCITATION, floor):
            return TotalFailureTest(False, math.nan, spread, growth)
        a = float(np.cov(delivered, cmd)[0, 1] / np.var(cmd, ddof=1))
        return TotalFailureTest(bool(growing and a < TOTAL_GAIN), a, spread, growth)
