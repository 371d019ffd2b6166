"""Computed torque on the nominal model, the model-based baseline.

τ = M(q)(q̈_d + Kd ė + Kp e) + C(q, q̂̇)q̂̇ + G(q) + D q̂̇, with e = q_d − q and
ė = q̇_d − q̂̇ (the PD convention of eq. 3.36). With the exact model the error obeys
ë + Kd ė + Kp e = 0 on every joint: a designed second-order response, ωn = √Kp,
ζ = Kd / (2√Kp).
"""

from __future__ import annotations

import numpy as np

from anat_mj.config.params import GainLike, broadcast_gain, check_gain
from anat_mj.control.ftc_common import WorldAxisController
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.stages import ControlInput

__all__ = ["ComputedTorqueController"]


class ComputedTorqueController(WorldAxisController):
    """Feedback linearisation on the nominal model.

    Args:
        kp: Kp [1/s²], scalar or per joint. Default 100 (ωn = 10 rad/s).
        kd: Kd [1/s], scalar or per joint. Default 20 (ζ = 1 with the default Kp).
    """

    name = "computed_torque"

    def __init__(self, kp: GainLike = 100.0, kd: GainLike = 20.0) -> None:
        self._kp = check_gain(self.name, "kp", kp)
        self._kd = check_gain(self.name, "kd", kd, positive=False)

    def reset(self, nominal: NominalStack | NominalModel) -> None:
        stack = self._worlds(nominal)
        W, n = stack.W, stack.n
        self.kp = broadcast_gain(self.name, "kp", self._kp, n)
        self.kd = broadcast_gain(self.name, "kd", self._kd, n)
        self._eval = stack.evaluator()
        self._M, self._h = np.zeros((W, n, n)), np.zeros((W, n))
        self._e, self._acc = np.zeros((W, n)), np.zeros((W, n))

    def _compute(self, u: ControlInput) -> np.ndarray:
        ref, e, acc = u.reference, self._e, self._acc
        np.subtract(ref.q, u.q, out=e)
        np.multiply(self.kp, e, out=acc)
        np.subtract(ref.qd, u.qd, out=e)
        e *= self.kd
        acc += e
        acc += ref.qdd
        self._eval.dynamics(u.q, u.qd, self._M, self._h)
        # numpy's stacked matmul: each world's dgemv, as np.dot (tests/test_evaluate.py)
        np.matmul(self._M, acc[:, :, None], out=self.tau[:, :, None])
        self.tau += self._h
        return self.tau
