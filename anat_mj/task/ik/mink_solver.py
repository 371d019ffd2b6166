"""CLIK as mink's quadratic program (solver daqp).

Tasks and limits, on the solver's own nominal model:

- ``FrameTask`` on the tool site: position always; orientation cost only when the
  sample holds an orientation (otherwise the target's rotation is the current one,
  so SE(3)'s log does not couple a rotation error into the position error);
- ``PostureTask`` (small cost) towards the posture, and ``DampingTask`` (velocity
  regularisation);
- ``ConfigurationLimit`` and, when given, ``VelocityLimit``;
- ``DofFreezingTask`` for frozen joints, as an *equality constraint* (held exactly);
- ``CollisionAvoidanceLimit`` between the arm's collision geoms and the obstacle
  geoms, when the model has obstacles.

The CLIK law of :mod:`anat_mj.task.ik.solver` maps onto mink's task gain α (the
fraction of the error removed per solve): with α = min(1, K_p dt) and the target
``p_ref + ṗ_ff dt / α``, the task asks J v dt = α (p_ref − p) + ṗ_ff dt, that is
J v = ṗ_ff + K_p (p_ref − p), with ṗ_ff = ṗ_ref + ½ p̈_ref dt as in the base module.
"""

from __future__ import annotations

from collections.abc import Sequence

import mink
import mujoco
import numpy as np

from anat_mj.task.clearance import ClearanceQuery
from anat_mj.task.errors import IkSolveError, check_number
from anat_mj.task.ik.solver import DEFAULT_GAIN, IkSolver, quat_error
from anat_mj.task.path import PathSample

__all__ = ["MinkSolver"]


class MinkSolver(IkSolver):
    """mink's differential IK (a QP per solve).

    Parameters
    ----------
    model, site, gain, posture, velocity_limit
        See :class:`~anat_mj.task.ik.solver.IkSolver`.
    position_cost : float
        FrameTask position cost [1/m].
    orientation_cost : float
        FrameTask orientation cost [1/rad] when an orientation is held.
    posture_cost : float
        PostureTask cost [1/rad].
    posture_gain : float
        Rate [1/s] at which the posture error is asked to decay: the PostureTask's gain
        is ``min(1, posture_gain * dt)`` (mink's default gain 1 would ask for the
        whole posture error in one solve: joint jumps of the null space).
    damping_cost : float
        DampingTask cost (velocity regularisation).
    lm_damping : float
        Levenberg-Marquardt damping of the FrameTask.
    obstacles : sequence of str, optional
        Obstacle geom names; every ``obstacle_*`` geom when None.
    collision_min_distance : float
        Distance the collision limit keeps between arm and obstacle geoms [m].
    collision_detection_distance : float
        Distance at which the collision limit becomes active [m].
    collision_gain : float
        Fraction (0, 1] of the remaining clearance the geoms may close per solve.
    solver : str
        qpsolvers backend.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        site: str = "tool",
        gain: float = DEFAULT_GAIN,
        posture: Sequence[float] | np.ndarray | None = None,
        velocity_limit: float | Sequence[float] | np.ndarray | None = None,
        position_cost: float = 1.0,
        orientation_cost: float = 1.0,
        posture_cost: float = 1e-3,
        posture_gain: float = 1.0,
        damping_cost: float = 1e-4,
        lm_damping: float = 1e-6,
        obstacles: Sequence[str] | None = None,
        collision_min_distance: float = 0.01,
        collision_detection_distance: float = 0.05,
        collision_gain: float = 0.5,
        solver: str = "daqp",
    ) -> None:
        super().__init__(
            model, site=site, gain=gain, posture=posture, velocity_limit=velocity_limit
        )
        self.site = site
        self.orientation_cost = check_number(orientation_cost, "orientation_cost")
        self.solver_name = solver
        self.configuration = mink.Configuration(self.model)
        self.frame = mink.FrameTask(
            site,
            "site",
            position_cost=check_number(position_cost, "position_cost"),
            orientation_cost=0.0,
            lm_damping=check_number(lm_damping, "lm_damping", strict=False),
        )
        self.posture_task = mink.PostureTask(
            self.model, cost=check_number(posture_cost, "posture_cost", strict=False)
        )
        self.posture_task.set_target(self.posture)
        self.posture_gain = check_number(posture_gain, "posture_gain [1/s]", strict=False)
        self.tasks: list[mink.Task] = [self.frame, self.posture_task]
        if check_number(damping_cost, "damping_cost", strict=False) > 0.0:
            self.tasks.append(mink.DampingTask(self.model, cost=damping_cost))
        self.limits: list[mink.Limit] = [mink.ConfigurationLimit(self.model)]
        finite = np.isfinite(self.velocity_limit)
        if finite.any():
            velocities = {
                self.model.joint(j).name: float(self.velocity_limit[j])
                for j in np.flatnonzero(finite)
            }
            self.limits.append(mink.VelocityLimit(self.model, velocities))
        self.clearance = ClearanceQuery(self.model, obstacles)
        if len(self.clearance):
            self.limits.append(
                mink.CollisionAvoidanceLimit(
                    self.model,
                    geom_pairs=[(self.clearance.arm.tolist(), self.clearance.obstacles.tolist())],
                    gain=check_number(collision_gain, "collision_gain"),
                    minimum_distance_from_collisions=check_number(
                        collision_min_distance, "collision_min_distance [m]", strict=False
                    ),
                    collision_detection_distance=check_number(
                        collision_detection_distance, "collision_detection_distance [m]"
                    ),
                )
            )
        self._freezers: dict[frozenset[int], mink.DofFreezingTask] = {}
        self._target = np.zeros(7)  # wxyz_xyz

    def _freezer(self, frozen: frozenset[int]) -> list[mink.Task]:
        if not frozen:
            return []
        task = self._freezers.get(frozen)
        if task is None:
            dofs = [int(self.model.jnt_dofadr[j]) for j in sorted(frozen)]
            task = mink.DofFreezingTask(self.model, dof_indices=dofs)
            self._freezers[frozen] = task
        return [task]

    def _velocity(
        self, q: np.ndarray, target: PathSample, dt: float, frozen: frozenset[int]
    ) -> tuple[np.ndarray, float, float]:
        configuration = self.configuration
        configuration.update(q)
        data = configuration.data
        position = data.site_xpos[self.site_id]
        position_error = float(np.linalg.norm(target.position - position))
        alpha = min(1.0, self.gain * dt)
        self.frame.gain = alpha
        self.posture_task.gain = min(1.0, self.posture_gain * dt)
        wxyz_xyz = self._target
        feedforward = target.velocity + (0.5 * dt) * target.acceleration
        wxyz_xyz[4:] = target.position + feedforward * (dt / alpha)
        orientation_error = 0.0
        if target.orientation is None:
            self.frame.set_orientation_cost(0.0)
            mujoco.mju_mat2Quat(wxyz_xyz[:4], data.site_xmat[self.site_id])
        else:
            self.frame.set_orientation_cost(self.orientation_cost)
            wxyz_xyz[:4] = target.orientation
            orientation_error = float(
                np.linalg.norm(quat_error(target.orientation, data.site_xmat[self.site_id]))
            )
        self.frame.set_target(mink.SE3(wxyz_xyz=wxyz_xyz.copy()))
        try:
            qdot = mink.solve_ik(
                configuration,
                self.tasks,
                dt,
                self.solver_name,
                limits=self.limits,
                constraints=self._freezer(frozen),
            )
        except mink.NoSolutionFound as exc:
            raise IkSolveError(
                f"mink ({self.solver_name}) found no solution at q={q.tolist()} with "
                f"frozen joints {sorted(frozen)}"
            ) from exc
        return np.asarray(qdot, dtype=float), position_error, orientation_error
