"""One nominal-model evaluation per tick, in MuJoCo calls only (no numpy solve).

The observers' own scratch ``MjData`` of the *nominal* model (never the plant's):
M(q) is built by ``mj_crb`` and factorised by ``mj_factorM``, so the acceleration
a = M⁻¹(τ − C q̇ − G − D q̇) is one ``mj_solveM`` and Δτ̂ = M z one ``mj_mulM``. This is
the same algebra as :meth:`anat_mj.model.nominal.NominalModel.dynamics` + ``np.linalg.solve``
(equal to rounding), at a fraction of the per-tick cost.
"""

from __future__ import annotations

import mujoco
import numpy as np

from anat_mj.model.nominal import NominalModel


class ModelEvaluator:
    """Scratch evaluation of the nominal model at one configuration.

    Args:
        nominal: The nominal model (only its MjModel is used).
    """

    def __init__(self, nominal: NominalModel) -> None:
        self.m = nominal.model
        self.d = mujoco.MjData(self.m)
        n = nominal.n
        self._h = np.zeros(n)
        self._rhs = np.zeros(n)
        self._rhs2 = self._rhs.reshape(1, -1)
        # MjData's array attributes build a new view on every access: keep them
        #: (n,) the configuration of the next :meth:`acceleration_at_qpos` (writable).
        self.qpos = self.d.qpos
        self._qvel = self.d.qvel
        self._passive = self.d.qfrc_passive

    def acceleration(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, out: np.ndarray) -> None:
        """out ← M(q)⁻¹ (τ − C(q, q̇)q̇ − G(q) − D q̇) [m/s² or rad/s²]; M(q) stays
        factorised for :meth:`mul_m` until the next call.

        Args:
            q: (n,) configuration [m or rad].
            qd: (n,) velocity [m/s or rad/s].
            tau: (n,) commanded torque [N or N·m].
            out: (n,) or (1, n) destination.
        """
        np.copyto(self.qpos, q)
        self.acceleration_at_qpos(qd, tau, out)

    def acceleration_at_qpos(self, qd: np.ndarray, tau: np.ndarray, out: np.ndarray) -> None:
        """:meth:`acceleration` at the configuration already written into :attr:`qpos`
        (saves a copy per tick)."""
        m, d = self.m, self.d
        np.copyto(self._qvel, qd)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_crb(m, d)
        mujoco.mj_factorM(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self._h)
        mujoco.mj_passive(m, d)
        np.subtract(tau, self._h, out=self._rhs)
        self._rhs += self._passive  # − (C q̇ + G + D q̇): qfrc_passive = −D q̇ (+ springs)
        mujoco.mj_solveM(m, d, out if out.ndim == 2 else out.reshape(1, -1), self._rhs2)

    def mul_m(self, z: np.ndarray, out: np.ndarray) -> None:
        """out ← M(q) z at the configuration of the last :meth:`acceleration`."""
        mujoco.mj_mulM(self.m, self.d, out, z)
