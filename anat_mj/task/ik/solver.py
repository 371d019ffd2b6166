"""The differential-IK interface: the family's abstract base and its value object.

A solver maps the current joint positions and a Cartesian reference sample to the
joint reference of the next control period (closed-loop inverse kinematics, CLIK):

.. math:: \\dot q_d = J^+ (\\dot p_{ff} + K_p (p_{ref} - p(q))), \\qquad
          q_d = q + \\dot q_d \\, dt, \\qquad
          \\dot p_{ff} = \\dot p_{ref} + \\tfrac12 \\ddot p_{ref} \\, dt,

with the task's null space used for posture and obstacles. ``p_ref`` is sampled at the
time of ``q``; ṗ_ff is the mean reference velocity over the period to second order,
which removes the lag ``p̈ dt / (2 K_p)`` that ṗ_ref alone leaves. What remains comes
from linearising the kinematics over one period and scales with dt (on a 4 cm triangle
at 5 cm/s and 100 Hz: 6 µm max instead of 37 µm; 12 µm at 50 Hz, 3 µm at 200 Hz).

``q̈_d`` is the backward difference of successive ``q̇_d`` (zero on the first solve after
:meth:`IkSolver.reset`): first-order accurate, lagging half a period, and free of J̇
(the alternative J⁺(p̈ − J̇ q̇) needs ``mj_jacDot`` and a second solve). Pass the
previous step's ``q`` back in (the IK's own state, not the noisy measurement) so the
difference stays smooth.

Every solver works on its own *nominal* MjModel copy and MjData, never on the plant's.
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Sequence
from typing import NamedTuple

import mujoco
import numpy as np

from anat_mj.errors import quote
from anat_mj.task.errors import TaskDefinitionError, check_number, check_vector
from anat_mj.task.path import PathSample

__all__ = ["IkSolver", "IkStep", "default_posture", "quat_error"]

#: Default CLIK gain K_p [1/s].
DEFAULT_GAIN = 50.0


class IkStep(NamedTuple):
    """One IK solve.

    Attributes
    ----------
    q : ndarray, shape (nq,)
        Joint reference for the end of the period, ``q + qdot * dt`` within the
        joint limits [m or rad]: pass it back as the next solve's ``q``.
    qdot : ndarray, shape (nv,)
        Joint velocity reference [m/s or rad/s]; frozen joints 0 (exactly in
        the pseudo-inverse solver, to the QP's tolerance in mink's) and ``q`` unchanged.
    qddot : ndarray, shape (nv,)
        Joint acceleration reference [m/s² or rad/s²], finite difference of ``qdot``.
    position_error : float
        ‖p_ref − p(q)‖ at the ``q`` passed in, before the step [m].
    orientation_error : float
        Angle between the held and the current tool orientation at the ``q`` passed in
        [rad]; 0 when no orientation is held.
    """

    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    position_error: float
    orientation_error: float


def default_posture(model: mujoco.MjModel) -> np.ndarray:
    """The ``home`` keyframe when the model has one, else mid-range (0 for unlimited
    joints), shape (nq,)."""
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    if key >= 0:
        return model.key_qpos[key].copy()
    lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
    return np.where(model.jnt_limited.astype(bool), 0.5 * (lo + hi), 0.0)


def quat_error(target: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) [rad] that turns the current orientation (3x3 ``xmat``,
    flat (9,)) into ``target`` (w, x, y, z), in the world frame."""
    current, inverse, delta, velocity = np.empty(4), np.empty(4), np.empty(4), np.empty(3)
    mujoco.mju_mat2Quat(current, xmat)
    mujoco.mju_negQuat(inverse, current)
    mujoco.mju_mulQuat(delta, target, inverse)
    mujoco.mju_quat2Vel(velocity, delta, 1.0)
    return velocity


class IkSolver(ABC):
    """Base of the differential-IK solvers.

    Parameters
    ----------
    model : mujoco.MjModel
        The *nominal* model (with the obstacles added, if any); the solver deep-copies
        it and owns its MjData, so it can never touch the plant's. Hinge and slide
        joints only (nq == nv).
    site : str
        The tool site.
    gain : float
        CLIK gain K_p [1/s]; the position error decays by ``K_p dt`` per solve, so keep
        ``K_p dt <= 1``.
    posture : array_like, shape (nq,), optional
        Posture the redundancy is driven towards; :func:`default_posture` when None.
    velocity_limit : array_like or float, optional
        Largest |q̇| per joint [m/s or rad/s]; unlimited when None.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        site: str = "tool",
        gain: float = DEFAULT_GAIN,
        posture: Sequence[float] | np.ndarray | None = None,
        velocity_limit: float | Sequence[float] | np.ndarray | None = None,
    ) -> None:
        self.model = copy.deepcopy(model)
        self.data = mujoco.MjData(self.model)
        if self.model.nq != self.model.nv:
            raise TaskDefinitionError(
                f"model: expected hinge and slide joints only (nq == nv), got nq="
                f"{self.model.nq}, nv={self.model.nv}"
            )
        self.nv = self.model.nv
        self.site_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self.site_id < 0:
            raise TaskDefinitionError(f"site: {site!r} not in the model")
        self.gain = check_number(gain, "gain [1/s]")
        self.posture = (
            default_posture(self.model)
            if posture is None
            else check_vector(posture, self.nv, "posture")
        )
        if velocity_limit is None:
            self.velocity_limit = np.full(self.nv, np.inf)
        else:
            try:
                limit = np.broadcast_to(np.asarray(velocity_limit, dtype=float), (self.nv,))
            except (TypeError, ValueError) as exc:
                raise TaskDefinitionError(
                    f"velocity_limit: expected a number or {self.nv} numbers, got "
                    f"{quote(velocity_limit)}"
                ) from exc
            if not np.all(limit > 0.0):
                raise TaskDefinitionError(
                    f"velocity_limit: expected values > 0, got {quote(velocity_limit)}"
                )
            self.velocity_limit = limit.copy()
        limited = self.model.jnt_limited.astype(bool)
        self.lower = np.where(limited, self.model.jnt_range[:, 0], -np.inf)
        self.upper = np.where(limited, self.model.jnt_range[:, 1], np.inf)
        self._previous_qdot: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the previous q̇ (the next ``qddot`` is 0)."""
        self._previous_qdot = None

    def tool_position(self, q: np.ndarray) -> np.ndarray:
        """Tool-site position (3,) [m] at ``q`` on the nominal model."""
        self.data.qpos[:] = q
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site_id].copy()

    def solve(
        self,
        q: np.ndarray,
        target: PathSample,
        dt: float,
        frozen: frozenset[int] = frozenset(),
    ) -> IkStep:
        """One CLIK step: the solver's q̇, ``q + q̇ dt`` clipped to the joint range with the
        frozen joints held at ``q``, and q̈ the difference from the previous q̇.

        Parameters
        ----------
        q : ndarray, shape (nq,)
            Current joint positions [m or rad] (the previous step's ``q``, or an
            estimate; never the plant's state).
        target : PathSample
            Reference at the time of ``q`` (the start of the period, *not* its end:
            mixing the two leaves a lag ‖ṗ‖·dt); its ``orientation`` (or None) says
            whether the tool orientation is held.
        dt : float
            Control period of the IK [s].
        frozen : frozenset of int
            Indices (0-based, ``q1`` is 0) of joints that must not move (a locked or
            isolated actuator); the others carry the task.
        """
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nv,):
            raise TaskDefinitionError(f"q: expected shape ({self.nv},), got {q.shape}")
        check_number(dt, "dt [s]")
        for j in frozen:
            if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 0 <= j < self.nv:
                raise TaskDefinitionError(
                    f"frozen: expected joint indices 0..{self.nv - 1}, got {sorted(frozen)}"
                )
        qdot, position_error, orientation_error = self._velocity(q, target, dt, frozen)
        q_next = np.clip(q + qdot * dt, self.lower, self.upper)
        for j in frozen:
            q_next[j] = q[j]
        previous = self._previous_qdot
        self._previous_qdot = qdot.copy()
        qddot = np.zeros(self.nv) if previous is None else (qdot - previous) / dt
        return IkStep(q_next, qdot, qddot, position_error, orientation_error)

    @abstractmethod
    def _velocity(
        self, q: np.ndarray, target: PathSample, dt: float, frozen: frozenset[int]
    ) -> tuple[np.ndarray, float, float]:
        """The step's q̇ [m/s or rad/s] from :meth:`solve`'s checked inputs, and the
        position [m] and orientation [rad] errors at ``q``."""
