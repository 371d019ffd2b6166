"""PD control, eq. 3.36: τ = Kp·e + Kd·ė, with e = q_d − q."""

from __future__ import annotations

import numpy as np

from anat_mj.config.params import ParameterError, refuse_booleans
from anat_mj.control.ftc_common import WorldAxisController, check_fhat_source_name
from anat_mj.errors import ScenarioError
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.stages import ControlInput

__all__ = ["PDController", "gain_vector"]


def gain_vector(name: str, value: float | list[float], n: int) -> np.ndarray:
    """A per-joint gain from a scalar or a list of n values, all finite and >= 0."""
    refuse_booleans(name, value)
    gains = np.asarray(value, float)
    gains = np.full(n, gains) if gains.ndim == 0 else gains
    if gains.shape != (n,) or not np.isfinite(gains).all() or (gains < 0).any():
        raise ParameterError(f"{name}: expected a number >= 0 or a list of {n}, got {value!r}")
    return gains


class PDController(WorldAxisController):
    """Joint PD (eq. 3.36), defaults Kp = 5.8, Kd = 4.2 (eqs. 3.37–3.38).

    Args:
        kp: Proportional gain [N·m/rad or N/m], scalar or one per joint.
        kd: Derivative gain [N·m·s/rad or N·s/m].
        gravity_compensation: Add the nominal model's G(q). Eq. 3.36 has no such
            term; on the physics plant the lift q1 carries the whole arm (eq. 1.20),
            which Kp = 5.8 N/m alone cannot hold (a static error of tens of meters),
            so it is on by default. Set false for eq. 3.36 verbatim.
        fhat_source: Which FDI bank's f̂ the loop subtracts on a joint whose
            actuator fault the supervisor isolated (the observer type, e.g.
            ``momentum``); default: the first actuator bank.
    """

    def __init__(
        self,
        kp: float | list[float] = 5.8,
        kd: float | list[float] = 4.2,
        gravity_compensation: bool = True,
        fhat_source: str | None = None,
    ) -> None:
        self.fhat_source = check_fhat_source_name("pd", fhat_source)
        self._kp_given, self._kd_given = kp, kd
        if not isinstance(gravity_compensation, bool):
            raise ScenarioError(
                f"gravity_compensation: expected true or false, got {gravity_compensation!r}"
            )
        self.gravity_compensation = gravity_compensation
        for name, value in (("kp", kp), ("kd", kd)):
            values = np.atleast_1d(np.asarray(value, dtype=float))
            if not np.isfinite(values).all() or (values < 0).any():
                raise ScenarioError(f"{name}: expected finite gains >= 0, got {value!r}")

    def reset(self, nominal: NominalStack | NominalModel) -> None:
        stack = self._worlds(nominal)
        W, n = stack.W, stack.n
        self.kp = gain_vector("kp", self._kp_given, n)
        self.kd = gain_vector("kd", self._kd_given, n)
        self._error = np.zeros((W, n))  # scratch
        if self.gravity_compensation:
            self._eval = stack.evaluator()
            self._gravity, self._zero = np.zeros((W, n)), np.zeros((W, n))

    def _compute(self, u: ControlInput) -> np.ndarray:
        ref, tau, e = u.reference, self.tau, self._error  # in place: runs every tick
        np.subtract(ref.q, u.q, out=e)
        np.multiply(self.kp, e, out=tau)
        np.subtract(ref.qd, u.qd, out=e)
        e *= self.kd
        tau += e
        if self.gravity_compensation:
            self._eval.bias_forces(u.q, self._zero, self._gravity)
            tau += self._gravity
        return tau
