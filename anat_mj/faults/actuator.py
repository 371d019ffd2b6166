"""Actuator faults, applied inside ``mjcb_act_gain`` / ``mjcb_act_bias``.

MuJoCo computes an actuator's force as gain·ctrl + bias. A faulted actuator's
private copy is switched to ``gaintype=user`` (if it has a multiplicative fault) and
``biastype=user`` (if it has an additive one); the others keep their plain motor. With
c the command and β_i each fault's profile, the faults compose as

    gain = g0 · Π_LoE (1 − m·β) · Π_float (1 − β) · Π_stuck (1 − β)
    bias = Σ_bias m·β + Σ_stuck β·τ_s       (τ_s: the command at the stuck onset)
    τ    = sat_L(gain·c + bias),   L = L0 − β·(L0 − m)   (saturation, if any)

MuJoCo then clamps τ to ``forcerange``. Everything is a function of ``d.time``,
``d.ctrl`` and the fault's record, so repeated calls per step are harmless.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from anat_mj.faults.profiles import Profile
from anat_mj.faults.spec import FaultSpec

__all__ = ["ActuatorChannel", "ActuatorFault"]

GAIN_TYPES = frozenset({"loss_of_effectiveness", "float", "stuck"})
BIAS_TYPES = frozenset({"bias", "stuck", "saturation"})


class ActuatorFault:
    """One actuator fault: its profile and, for ``stuck``, the frozen torque."""

    def __init__(self, spec: FaultSpec, rng: np.random.Generator) -> None:
        self.kind = spec.type
        self.m = spec.magnitude
        self.profile = Profile(spec, rng)
        self.hold: float | None = None


class ActuatorChannel:
    """All faults on one actuator, evaluated at (t, command).

    Args:
        faults: The faults on this actuator, in definition order.
        gain0: The actuator's own gain (``gainprm[0]``, the motor's gear-free gain).
        limit: L0, the symmetric force limit [N or N·m] saturation reduces from.
    """

    def __init__(self, faults: Sequence[ActuatorFault], gain0: float, limit: float) -> None:
        self.faults = tuple(faults)
        self.gain0 = gain0
        self.limit = limit
        self.needs_gain = any(f.kind in GAIN_TYPES for f in faults)
        self.needs_bias = any(f.kind in BIAS_TYPES for f in faults)
        self._gain_faults = tuple(f for f in faults if f.kind in GAIN_TYPES)
        self._bias_faults = tuple(f for f in faults if f.kind in ("bias", "stuck"))
        self._sat = tuple(f for f in faults if f.kind == "saturation")

    def reset(self) -> None:
        for f in self.faults:
            f.hold = None

    def steady_until(self, t: float) -> float:
        """A time [s] before which :meth:`gain` and :meth:`bias` keep their values at t,
        whatever the command: the profiles' (:meth:`Profile.steady_until`), where no
        fault reads the command (``stuck`` captures it, ``saturation`` clips it);
        t itself otherwise (no interval)."""
        if self._sat or any(f.kind == "stuck" for f in self.faults):
            return t
        return min((f.profile.steady_until(t) for f in self.faults), default=math.inf)

    def _capture(self, t: float, c: float) -> None:
        for f in self.faults:
            if f.kind == "stuck" and f.hold is None and f.profile.started(t):
                f.hold = c

    def gain(self, t: float, c: float) -> float:
        """Gain at time t [s] for command c (MuJoCo multiplies it by c)."""
        g = self.gain0
        for f in self._gain_faults:
            if f.kind == "stuck":
                self._capture(t, c)
            beta = f.profile.beta(t)
            g *= 1.0 - (f.m * beta if f.kind == "loss_of_effectiveness" else beta)
        return g

    def bias(self, t: float, c: float) -> float:
        """Bias at time t [s] for command c [N or N·m] (added to gain·c)."""
        b = 0.0
        for f in self._bias_faults:
            beta = f.profile.beta(t)
            if f.kind == "bias":
                b += f.m * beta
            else:
                self._capture(t, c)
                if f.hold is not None:
                    b += beta * f.hold
        if not self._sat:
            return b
        tau = self.gain(t, c) * c + b
        limit = self.limit
        for f in self._sat:
            limit = min(limit, self.limit - f.profile.beta(t) * (self.limit - f.m))
        return b + min(max(tau, -limit), limit) - tau
