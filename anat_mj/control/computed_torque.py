"""Computed torque on the nominal model, the model-based baseline.

τ = M(q)(q̈_d + Kd ė + Kp e) + C(q, q̂̇)q̂̇ + G(q) + D q̂̇, with e = q_d − q and
ė = q̇_d − q̂̇ (the PD convention of eq. 3.36). With the exact model the error obeys
ë + Kd ė + Kp e = 0 on every joint: a designed second-order response, ωn = √Kp,
ζ = Kd / (2√Kp).
"""

from __future__ import annotations

import numpy as np

from anat_mj.config.params import GainLike, broadcast_gain, check_gain
from anat_mj.stages import ControlInput, Controller
from anat_mj.model.nominal import NominalModel


class ComputedTorqueController(Controller):
    """Feedback linearisation on the nominal model.

    Args:
        kp: Kp [1/s²], scalar or per joint. Default 100 (ωn = 10 rad/s).
        kd: Kd [1/s], scalar or per joint. Default 20 (ζ = 1 with the default Kp).
    """

    name = "computed_torque"

    def __init__(self, kp: GainLike = 100.0, kd: GainLike = 20.0) -> None:
        self._kp = check_gain(self.name, "kp", kp)
        self._kd = check_gain(self.name, "kd", kd, positive=False)

    def reset(self, nominal: NominalModel) -> None:
        n = nominal.n
        self.nominal = nominal
        self.kp = broadcast_gain(self.name, "kp", self._kp, n)
        self.kd = broadcast_gain(self.name, "kd", self._kd, n)
        self._e = np.zeros(n)
        self._acc = np.zeros(n)
        self.tau = np.zeros(n)

    def compute(self, u: ControlInput) -> np.ndarray:
        ref, e, acc = u.reference, self._e, self._acc
        np.subtract(ref.q, u.q, out=e)
        np.multiply(self.kp, e, out=acc)
        np.subtract(ref.qd, u.qd, out=e)
        e *= self.kd
        acc += e
        acc += ref.qdd
        M, h = self.nominal.dynamics(u.q, u.qd)
        np.dot(M, acc, out=self.tau)
        self.tau += h
        return self.tau
