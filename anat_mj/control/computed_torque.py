"""Computed torque on the nominal model, the model-based baseline.

τ = M(q)(q̈_d + Kd ė + Kp e) + C(q, q̂̇)q̂̇ + G(q) + D q̂̇, with e = q_d − q and
ė = q̇_d − q̂̇ (the PD convention of eq. 3.36). With the exact model the error obeys
ë + Kd ė + Kp e = 0 on every joint: a designed second-order response, ωn = √Kp,
ζ = Kd / (2√Kp).

With ``compensation: always`` it is a disturbance-observer-based computed torque: the
FDI bank's estimate f̂ of the joint forces the nominal model misses (a fault, and the
mismatch) is subtracted on every joint from t = 0, τ ← τ − f̂, so an actuator fault is
cancelled as fast as f̂ follows it (1/K for the momentum observer), with no wait for
an isolation (docs/control.md, docs/benchmark.md).
"""

from __future__ import annotations

import numpy as np

from anat_mj.config.params import GainLike, ParameterError, broadcast_gain, check_gain
from anat_mj.control.ftc_common import WorldAxisController, check_fhat_source_name
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.stages import ControlInput

__all__ = ["ComputedTorqueController"]


class ComputedTorqueController(WorldAxisController):
    """Feedback linearisation on the nominal model.

    Args:
        kp: Kp [1/s²], scalar or per joint. Default 100 (ωn = 10 rad/s).
        kd: Kd [1/s], scalar or per joint. Default 20 (ζ = 1 with the default Kp).
        compensation: ``"loop"`` (default): the controller ignores f̂ and the loop
            subtracts it on a joint once the supervisor accommodates an isolated
            actuator fault; ``"always"``: the controller subtracts f̂ on every joint
            from t = 0.
        fhat_source: The observer type of the FDI bank whose f̂ is used (None: the
            first bank that isolates actuator faults).
    """

    name = "computed_torque"

    def __init__(
        self,
        kp: GainLike = 100.0,
        kd: GainLike = 20.0,
        compensation: str = "loop",
        fhat_source: str | None = None,
    ) -> None:
        self._kp = check_gain(self.name, "kp", kp)
        self._kd = check_gain(self.name, "kd", kd, positive=False)
        if compensation not in ("loop", "always"):
            raise ParameterError(
                f"{self.name}.compensation: expected 'loop' or 'always', got {compensation!r}"
            )
        self.fault_compensation = compensation  # type: ignore[assignment]
        self.fhat_source = check_fhat_source_name(self.name, fhat_source)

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
        if self.fault_compensation == "always":
            self.tau -= u.fhat
        return self.tau
