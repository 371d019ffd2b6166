"""A task-space reference solved inside the loop: a ``tool_path`` through differential IK.

:class:`TaskTrajectory` is a :class:`~anat_mj.loop.reference.Trajectory` like the
joint-space ones, so the controller sees the same :class:`ReferenceSample`. Every
``1 / ik.rate`` seconds it solves one CLIK step (``anat_mj.task.ik``) from its own
state ``q_ik`` toward the path sample at that time; between solves the joint
reference moves on linearly with the solved velocity (q_d = q_ik + q̇ (t − t_k),
q̇_d = q̇, q̈_d = the solver's finite-difference q̈). It sees only the nominal model
(with the scene's obstacles), the path and the supervisor's braked joints
(:meth:`freeze`), never the plant (docs/task.md, "In the loop").

Before ``start`` [s] the tool approaches the first waypoint from its initial position
(a quintic); the path's own time starts at ``start``.
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, cast

import numpy as np

from anat_mj.loop.reference import Trajectory
from anat_mj.stages import ReferenceSample
from anat_mj.task.ik import IkSolver, make_solver
from anat_mj.task.path import PathSample, ToolPath, quintic

if TYPE_CHECKING:
    from anat_mj.config.reference import ToolPathReference
    from anat_mj.config.scenario import Scenario
    from anat_mj.model.nominal import NominalModel

__all__ = ["REACHABLE_TOLERANCE", "RECONVERGE", "TaskTrajectory", "task_trajectory", "tool_path"]

#: Time the IK is given to re-converge after a joint is frozen [s].
RECONVERGE = 0.5
#: The IK's kinematic error [m] above which the path is reported unreachable: the
#: completion tolerance (a path the IK cannot follow within it cannot be completed).
REACHABLE_TOLERANCE = 5e-3


def tool_path(scenario: Scenario) -> ToolPath:
    """The scenario's ``tool_path`` reference as a :class:`ToolPath`."""
    ref = cast("ToolPathReference", scenario.reference)
    waypoints = np.asarray(ref.waypoints, float)
    return ToolPath(waypoints, ref.speed, ref.cycles, ref.orientation, ref.closed)


class TaskTrajectory(Trajectory):
    """Joint references from a tool path by differential IK at a fixed rate.

    Args:
        path: The tool path (world frame [m], timing from its own t = 0).
        solver: The IK solver, on the nominal model.
        q0: (n,) initial joint positions [m or rad] (the controller's estimate at t = 0).
        dt: Control period [s].
        rate: IK rate [Hz]; ``1 / (rate · dt)`` must be a whole number of ticks.
        start: Path start time [s].
    """

    def __init__(
        self,
        path: ToolPath,
        solver: IkSolver,
        q0: np.ndarray,
        dt: float,
        rate: float,
        start: float = 0.0,
    ) -> None:
        self.path, self.solver, self.start = path, solver, start
        self.every = max(1, round(1.0 / (rate * dt)))
        self.dt_ik = self.every * dt
        self.q_ik = np.asarray(q0, float).copy()
        self.q_seg = self.q_ik.copy()
        self.qdot = np.zeros_like(self.q_ik)
        self.qddot = np.zeros_like(self.q_ik)
        self.t_seg = -math.inf
        self.frozen: frozenset[int] = frozenset()
        self.solves = 0
        self.solve_time = 0.0  # wall-clock seconds spent in solve (benchmarks)
        #: The IK's own (kinematic, nominal-model) tool error ‖p_ref − p(q_ik)‖ [m], its
        #: largest on the path, leaving out RECONVERGE seconds after each freeze.
        self.max_position_error = 0.0
        self._settled_from = start
        self._p0 = solver.tool_position(self.q_ik)
        self._next = 0.0

    def freeze(self, joint: int, position: float) -> None:
        """Hold ``joint`` (0-based) at ``position`` [m or rad] from now on: the braked
        joint's measured angle, so that the IK carries the task with the others."""
        self.frozen = self.frozen | {joint}
        self.q_ik[joint] = position
        self.q_seg[joint] = position
        self.qdot[joint] = self.qddot[joint] = 0.0
        self._settled_from = max(self._settled_from, self._next + RECONVERGE)

    def path_sample(self, t: float) -> PathSample:
        """The tool reference at loop time ``t`` [s]: the path from ``start`` on; before
        it, a quintic approach from the initial tool position to the first waypoint."""
        if t >= self.start:
            return self.path.sample(t - self.start)
        s, ds, dds = quintic(t / self.start)
        delta = self.path.waypoints[0] - self._p0
        return PathSample(
            t=t,
            position=self._p0 + s * delta,
            velocity=(ds / self.start) * delta,
            acceleration=(dds / self.start**2) * delta,
            orientation=self.path.orientation,
            waypoint_index=0,
            cycle=0,
        )

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        if t + 1e-12 >= self._next:
            self._solve(t)
        np.multiply(self.qdot, t - self.t_seg, out=out.q)
        out.q += self.q_seg
        out.qd[:] = self.qdot
        out.qdd[:] = self.qddot
        return out

    def _solve(self, t: float) -> None:
        wall = time.perf_counter()
        step = self.solver.solve(self.q_ik, self.path_sample(t), self.dt_ik, self.frozen)
        self.solve_time += time.perf_counter() - wall
        self.solves += 1
        if t >= self._settled_from:
            self.max_position_error = max(self.max_position_error, step.position_error)
        self.q_seg[:] = self.q_ik
        self.qdot[:] = step.qdot
        self.qddot[:] = step.qddot
        frozen = list(self.frozen)
        self.qdot[frozen] = self.qddot[frozen] = 0.0
        self.q_ik[:] = step.q
        self.t_seg = t
        self._next = t + self.dt_ik - 0.5 * (self.dt_ik / self.every)


def task_trajectory(
    scenario: Scenario, nominal: NominalModel, q0: np.ndarray, obstacle_names: tuple[str, ...]
) -> TaskTrajectory:
    """The scenario's ``tool_path`` with its ``ik`` block, on ``nominal``'s model.

    Args:
        scenario: A scenario whose reference is ``tool_path``.
        nominal: The stages' model (with the scene's obstacles, if any).
        q0: (n,) initial joint estimate [m or rad].
        obstacle_names: The obstacle geoms the IK keeps the arm clear of (empty when
            ``ik.avoid_obstacles`` is false).
    """
    ik = scenario.ik
    posture = np.asarray(q0, float).copy()
    for name, value in ik.posture.items():
        posture[nominal.joint_names.index(name)] = value
    options = dict(ik.options)
    options.setdefault("posture", posture)
    options.setdefault("obstacles", list(obstacle_names))
    solver = make_solver(ik.solver, nominal.model, gain=ik.gain, **options)
    dt = scenario.timestep * scenario.substeps
    start = cast("ToolPathReference", scenario.reference).start
    return TaskTrajectory(tool_path(scenario), solver, q0, dt, ik.rate, start)
