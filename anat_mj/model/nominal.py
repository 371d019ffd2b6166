"""The nominal model: what a real controller knows about the arm.

Observers and controllers get a :class:`NominalModel`, never the plant. It wraps a
second MjModel (optionally with mismatched parameters, see
:func:`anat_mj.model.model_error.apply_model_error`) and its own scratch MjData, and
answers the rigid-body questions of eq. 1.17: M(q), and the bias forces
C(q, q̇)q̇ + G(q) plus the nominal viscous damping.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from anat_mj.errors import ModelParameterError

if TYPE_CHECKING:
    from anat_mj.model.evaluate import WorldEvaluator

__all__ = ["NominalModel", "NominalStack"]


class NominalModel:
    """A controller-side MuJoCo model of the arm.

    Args:
        model: The nominal MjModel (same joints as the plant, possibly other
            masses, inertias, damping and friction).
        control_period: The control period dt [s] the stages run at.

    Attributes:
        n: Number of joints (= nv; every ANAT joint has one DOF).
        joint_names: ``("q1", ..., "qn")``.
        torque_limit: (n,) symmetric actuator limit [N or N·m].
        q_range: (n, 2) joint limits [m or rad]; ±inf where unlimited.
        dt: The control period [s].
    """

    def __init__(self, model: mujoco.MjModel, control_period: float) -> None:
        if model.nq != model.nv:
            raise ModelParameterError(
                f"NominalModel: expected nq == nv (hinge/slide joints only), "
                f"got nq={model.nq}, nv={model.nv}"
            )
        if not control_period > 0:
            raise ModelParameterError(
                f"NominalModel.control_period: expected > 0 s, got {control_period!r}"
            )
        self.model = model
        self._data = mujoco.MjData(model)
        self.n = model.nv
        self.dt = float(control_period)
        self.joint_names = tuple(model.joint(i).name for i in range(model.njnt))
        self.torque_limit = np.abs(model.actuator_forcerange[:, 1]).copy()
        q_range = model.jnt_range.copy()
        q_range[~model.jnt_limited.astype(bool)] = [-np.inf, np.inf]
        self.q_range = q_range
        self._M = np.zeros((self.n, self.n))
        self._h = np.zeros(self.n)
        # MjData's array attributes build a new view on every access: keep them
        self._qpos, self._qvel = self._data.qpos, self._data.qvel
        self._passive = self._data.qfrc_passive

    def _set_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        d = self._data
        self._qpos[...] = q
        self._qvel[...] = qd
        mujoco.mj_kinematics(self.model, d)
        mujoco.mj_comPos(self.model, d)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q), shape (n, n), including the nominal armature. The returned array
        is reused by the next call: copy it to keep it."""
        self._set_state(q, np.zeros(self.n))
        mujoco.mj_crb(self.model, self._data)
        mujoco.mj_fullM(self.model, self._data, self._M)
        return self._M

    def bias_forces(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """C(q, q̇)q̇ + G(q) + D q̇, shape (n,) [N or N·m]: MuJoCo's ``qfrc_bias``
        minus its passive forces (joint damping). Reused by the next call."""
        self._set_state(q, qd)
        mujoco.mj_comVel(self.model, self._data)
        mujoco.mj_rne(self.model, self._data, 0, self._h)
        mujoco.mj_passive(self.model, self._data)
        self._h -= self._passive
        return self._h

    def dynamics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M(q), C q̇ + G + D q̇) at one state, in one kinematics pass."""
        h = self.bias_forces(q, qd)
        mujoco.mj_crb(self.model, self._data)  # reads nothing the bias forces wrote
        mujoco.mj_fullM(self.model, self._data, self._M)
        return self._M, h

    def forward_acceleration(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ = M(q)⁻¹ (τ − C q̇ − G − D q̇), shape (n,), a fresh array."""
        M, h = self.dynamics(q, qd)
        return np.linalg.solve(M, tau - h)


class NominalStack:
    """The nominal models of W worlds stepped together: what every stage receives.

    A single run is W = 1. Each world keeps its own :class:`NominalModel` (its own
    mismatch draw); the stack adds the per-tick evaluations over the world axis.

    Parameters
    ----------
    models : sequence of NominalModel
        One per world, with one joint set and one control period.
    active : (W,) bool ndarray, optional
        The worlds still running, read at every evaluation (the loop owns it and
        clears a world's flag when it ends); all True when None.

    Attributes
    ----------
    W, n : int
        Worlds and joints.
    dt : float
        The control period [s].
    joint_names : tuple of str
        ``("q1", ..., "qn")``.
    torque_limit : (W, n) ndarray
        Each world's symmetric actuator limit [N or N·m].
    q_range : (W, n, 2) ndarray
        Joint limits [m or rad]; ±inf where unlimited.
    """

    def __init__(self, models: Sequence[NominalModel], active: np.ndarray | None = None) -> None:
        self.models = tuple(models)
        if not self.models:
            raise ModelParameterError("NominalStack: expected at least one nominal model")
        first = self.models[0]
        for other in self.models[1:]:
            if other.joint_names != first.joint_names or other.dt != first.dt:
                raise ModelParameterError(
                    f"NominalStack: every world needs joints {first.joint_names} at dt = "
                    f"{first.dt} s, got {other.joint_names} at {other.dt} s"
                )
        self.W, self.n, self.dt = len(self.models), first.n, first.dt
        self.joint_names = first.joint_names
        self.active = np.ones(self.W, bool) if active is None else active
        self.torque_limit = np.stack([m.torque_limit for m in self.models])
        self.q_range = np.stack([m.q_range for m in self.models])
        self._evaluator: WorldEvaluator | None = None
        self._M = np.zeros((self.W, self.n, self.n))
        self._h = np.zeros((self.W, self.n))
        self._zeros = np.zeros((self.W, self.n))

    def __len__(self) -> int:
        return self.W

    def __getitem__(self, w: int) -> NominalModel:
        return self.models[w]

    @property
    def model(self) -> mujoco.MjModel:
        """The first world's nominal MjModel (the structure every world shares)."""
        return self.models[0].model

    def evaluator(self) -> WorldEvaluator:
        """A new :class:`~anat_mj.model.evaluate.WorldEvaluator` of these worlds: one
        scratch MjData per world, for a stage's own per-tick evaluations."""
        from anat_mj.model.evaluate import WorldEvaluator

        return WorldEvaluator([m.model for m in self.models], self.active)

    def _shared(self) -> WorldEvaluator:
        if self._evaluator is None:
            self._evaluator = self.evaluator()
        return self._evaluator

    def dynamics(self, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M(q) (W, n, n), C q̇ + G + D q̇ (W, n)) at (W, n) states; the arrays are
        reused by the next call."""
        self._shared().dynamics(q, qd, self._M, self._h)
        return self._M, self._h

    def bias_forces(self, q: np.ndarray, qd: np.ndarray | None = None) -> np.ndarray:
        """C(q, q̇)q̇ + G(q) + D q̇ (W, n) [N or N·m] (G alone when ``qd`` is None);
        reused by the next call."""
        self._shared().bias_forces(q, self._zeros if qd is None else qd, self._h)
        return self._h
