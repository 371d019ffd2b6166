"""Holding the controller's feedback of a joint whose reading jumps.

A bias or scale fault makes an encoder's reading jump by more than the joint can move in
one control period. The banks need a few tens of readings to isolate it, and meanwhile
the controller would act on the jump: the PD's proportional and damping terms kick the
joint, and the kick outlasts the correction (docs/fault-tolerance.md). A real drive's
plausibility check does what this class does: when the corrected reading leaves the
band around its prediction (last feedback + velocity·dt) by more than the encoder
noise can explain, the controller keeps the predicted position of that joint and the
velocity of *every* joint, while the banks still see the raw jump and isolate it.
Every joint's velocity, because the banks' velocity estimates of all joints come from
observers that read the jumping sensor through the coupled dynamics. The velocities fed
during the hold start from those of the tick before the jump and are moved on by the
nominal model's forward dynamics under the torque applied: frozen at their value
before the jump (the first version), they went stale within milliseconds, the damping
terms kicked the arm as the jump would have, and the kick bent the readings the
identification fits (150 random variants: 8 responses worse than none, against 3 with
the velocities integrated; docs/fault-tolerance.md). The test is on the
reading's second difference, y_k − 2y_{k−1} + y_{k−2} = q̈·dt² + noise, so it needs no
velocity estimate (an observer's lags in the transients of an actuator fault). The hold ends
when the supervisor's correction of that sensor changes (the corrected reading takes
over), when the reading comes back into the band (a lone spike), or after ``hold_time``
(the reading is then believed, as without a response).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from anat_mj.model.nominal import NominalModel

__all__ = ["ACCELERATION_BOUND", "JUMP_SIGMAS", "JumpHold"]

#: The band's half-width in encoder noise std: a reading's second difference has std
#: √6·σ, so noise alone leaves a 10·√6·σ band with probability ~1e-23 per tick.
JUMP_SIGMAS = 10.0
#: The joint accelerations the band allows for [rad/s² or m/s²]: the largest true
#: |q̈| measured on the example and thesis scenarios is 8.1e3 (q4 of
#: scenarios/examples/mixed_faults.yaml under its actuator fault, |Δ²q| = 8.1e-3 rad at
#: 1 kHz); the others stay under 0.5e3.
ACCELERATION_BOUND = 1.0e4


class JumpHold:
    """Per-joint hold of position and velocity feedback across a reading's jump.

    Args:
        joint_names: Joint names, in model order (for the event log).
        dt: Control period [s].
        noise_floor: (n,) encoder noise std [m or rad] (the datasheet figure the
            supervisor knows).
        hold_time: Longest hold [s]; after it the reading is believed again.
        nominal: The controller's model, optional. With it, the velocities fed during a
            hold are integrated from the tick before the jump with its forward dynamics
            under the torque applied (``torque``), so that they follow the arm; without
            it they are held constant.
        torque: (n,) the loop's applied-torque array [N or N·m], optional (read, never
            written: the torque of the last control period when :meth:`update` runs).
            Required with ``nominal``.
        braked: (n,) bool, optional: the supervisor's braked joints (read, never
            written); their fed velocity is 0.
    """

    def __init__(
        self,
        joint_names: tuple[str, ...],
        dt: float,
        noise_floor: np.ndarray,
        hold_time: float = 0.1,
        nominal: NominalModel | None = None,
        torque: np.ndarray | None = None,
        braked: np.ndarray | None = None,
    ) -> None:
        n = len(joint_names)
        if (nominal is None) != (torque is None):
            raise ValueError("JumpHold: nominal and torque go together")
        self.nominal, self.torque, self.braked = nominal, torque, braked
        self.joint_names = joint_names
        self.dt = dt
        self.hold_time = hold_time
        self.band = JUMP_SIGMAS * math.sqrt(6.0) * np.asarray(noise_floor, float)
        self.band += ACCELERATION_BOUND * dt * dt
        self.held = np.zeros(n, bool)
        self.any_held = False
        self._since = np.zeros(n)
        self._q = np.zeros(n)  # the feedback the controller got last tick
        self._qd = np.zeros(n)
        self._pred = np.zeros(n)
        self._dev = np.zeros(n)
        self._jumped = np.zeros(n, bool)
        self._out = np.zeros(n)  # the velocity feedback while a hold is on
        self._correction = np.zeros((2, n))
        self._y1 = np.zeros(n)  # the corrected readings one and two ticks ago
        self._y2 = np.zeros(n)
        self._ticks = 0

    def update(
        self,
        t: float,
        y: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        sensor_ok: np.ndarray,
        correction: tuple[np.ndarray, np.ndarray],
        events: list[dict[str, Any]],
        raw_believed: np.ndarray | None = None,
    ) -> np.ndarray:
        """Hold jumping joints' feedback; ``q`` is edited in place.

        Args:
            t: Time [s].
            y: (n,) the corrected readings [m or rad] (the supervisor's correction
                applied).
            q: (n,) position feedback [m or rad]; held joints are overwritten with their
                prediction.
            qd: (n,) velocity feedback [m/s or rad/s] (not edited).
            sensor_ok: (n,) bool, joints fed by their (corrected) reading; only these
                are held.
            raw_believed: (n,) bool, optional: joints whose sensor response the
                supervisor gave up on: never held (their reading is believed, as
                without a response).
            correction: (offset, gain), (n,) each: the supervisor's sensor corrections
                in force.
            events: The supervisor's event log; a hold's start and end are appended.

        Returns:
            (n,) the velocity feedback to use: ``qd``, or, while any joint is held, the
            velocities of the tick before the first jump, moved on by the nominal
            model's acceleration under the applied torque (held, without a model).
        """
        if self._ticks < 2:
            self._ticks += 1
            self._correction[0], self._correction[1] = correction
            self._shift(y)
            self._remember(q, qd)
            return qd
        np.multiply(self._y1, -2.0, out=self._dev)  # y − 2·y1 + y2
        self._dev += y
        self._dev += self._y2
        np.abs(self._dev, out=self._dev)
        jumped = np.greater(self._dev, self.band, out=self._jumped)
        self._shift(y)
        if jumped.any() or self.any_held:
            may_hold = sensor_ok if raw_believed is None else sensor_ok & ~raw_believed
            self._step(t, y, jumped, may_hold, correction, events)
        if not self.any_held:
            self._remember(q, qd)
            return qd
        # every joint's velocity: the banks' estimates of all joints read the jump; a
        # velocity frozen at its value before the jump is stale within milliseconds,
        # and a damping term acting on it kicks the arm as the jump would have
        np.copyto(self._out, self._qd)
        if self.nominal is not None:
            # explicit Euler from last tick's feedback (held joints at their prediction
            # there, not at the jumped reading) under the last period's torque
            self._out += self.dt * self.nominal.forward_acceleration(self._q, self._qd, self.torque)
            if self.braked is not None:
                self._out[self.braked] = 0.0  # a braked joint does not move
        np.copyto(q, self._pred, where=self.held)
        self._remember(q, self._out)
        return self._out

    def _shift(self, y: np.ndarray) -> None:
        self._y2, self._y1 = self._y1, self._y2  # swap buffers, then overwrite the newer
        np.copyto(self._y1, y)

    def _step(
        self,
        t: float,
        y: np.ndarray,
        jumped: np.ndarray,
        sensor_ok: np.ndarray,
        correction: tuple[np.ndarray, np.ndarray],
        events: list[dict[str, Any]],
    ) -> None:
        offset, gain = correction
        recorrected = (offset != self._correction[0]) | (gain != self._correction[1])
        self._correction[0], self._correction[1] = offset, gain
        # the held joints' prediction: the last feedback, moved on by its velocity
        np.multiply(self._qd, self.dt, out=self._pred)
        self._pred += self._q
        for j, joint in enumerate(self.joint_names):
            if recorrected[j]:  # new reading coordinates: no second difference across them
                self._y2[j] = self._y1[j]
            if self.held[j]:
                reason = None
                if recorrected[j]:
                    reason = "the sensor's correction took over"
                elif not sensor_ok[j]:
                    reason = "the sensor is substituted, or its reading believed"
                elif abs(y[j] - self._pred[j]) <= self.band[j]:
                    reason = "the reading came back to its prediction"
                elif t - self._since[j] >= self.hold_time - 1e-12:
                    reason = f"no correction within {self.hold_time:g} s: the reading is believed"
                if reason is not None:
                    self.held[j] = False
                    events.append(_event(t, joint, f"feedback released: {reason}"))
            elif jumped[j] and sensor_ok[j] and not recorrected[j]:
                self.held[j] = True
                self._since[j] = t
                jump = float(y[j] - self._pred[j])
                why = f"the reading jumped {jump:+.4g} in one period (band ±{self.band[j]:.2g})"
                events.append(_event(t, joint, f"feedback held at its prediction: {why}"))
        self.any_held = bool(self.held.any())

    def _remember(self, q: np.ndarray, qd: np.ndarray) -> None:
        np.copyto(self._q, q)
        np.copyto(self._qd, qd)


def _event(t: float, joint: str, action: str) -> dict[str, Any]:
    return {"time": t, "target": "sensor", "joint": joint, "bank": None, "action": action}
