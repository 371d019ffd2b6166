"""Classical damped-least-squares CLIK with a null-space term (thesis notation J, N).

.. math::

    J^+ = J^T (J J^T + \\lambda^2 I)^{-1}, \\qquad N = I - J^+ J, \\qquad
    \\dot q = J^+ (\\dot x_{ff} + K_p e) + N \\dot q_0,

on the *free* joints only: frozen joints are removed from J (reduced Jacobian), keep
q̇ = 0 exactly and are not in N either, so the others carry the task.
``q̇_0 = -k_posture (q - q_posture) + k_obs Σ (d_i - d) ∂d/∂q`` drives the posture and
pushes every arm geom closer than ``d_i`` to an obstacle away from it (the negative
gradient of ``k_obs/2 (d_i - d)²``).

N is the exact projector onto the null space of the reduced J (from its SVD, I − V_r V_rᵀ,
which equals I − J†J with the undamped J†): the damped J⁺ in N would leak the posture
term into the task wherever damping is active and leave a steady-state error.
The damping is variable (Maciejewski/Nakamura): λ² = λ_max² (1 − (σ_min/ε)²) inside
the singular region σ_min < ε, plus a floor λ_0² — exact pseudo-inverse elsewhere.

Joint limits: a joint whose step would cross its limit is saturated — its velocity is
set to land on the limit, it leaves the free set, its motion is subtracted from the
task (ẋ ← ẋ − J_s q̇_s) and the rest is solved again (as in the SNS algorithm); ``q``
is finally clipped to the range. A velocity limit scales the whole q̇ uniformly, which
keeps its direction (the tool stays on the path, it only lags).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from anat_mj.task.clearance import ClearanceQuery
from anat_mj.task.errors import check_number
from anat_mj.task.ik.solver import DEFAULT_GAIN, IkSolver, quat_error
from anat_mj.task.path import PathSample

__all__ = ["PinvSolver"]

#: Singular values below this fraction of the largest count as zero in N [-].
RANK_TOL = 1e-9


class PinvSolver(IkSolver):
    """Damped-least-squares CLIK with posture and obstacle terms in the null space.

    Parameters
    ----------
    model, site, gain, posture, velocity_limit
        See :class:`~anat_mj.task.ik.solver.IkSolver`.
    damping : float
        λ_max, the largest damping, reached at a singularity [m].
    singular_region : float
        ε, the smallest singular value [m] below which damping is added.
    damping_floor : float
        λ_0, a damping always present (numerical safety) [m].
    posture_gain : float
        k_posture [1/s]; 0 disables the posture term.
    obstacle_gain : float
        k_obs [1/(m·s) per (m/rad)]: repulsive null-space velocity per metre of
        intrusion into the influence distance; 0 disables it.
    influence_distance : float
        d_i [m]: arm-obstacle distances below it are pushed.
    obstacles : sequence of str, optional
        Obstacle geom names in ``model``; every ``obstacle_*`` geom when None.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        site: str = "tool",
        gain: float = DEFAULT_GAIN,
        posture: Sequence[float] | np.ndarray | None = None,
        velocity_limit: float | Sequence[float] | np.ndarray | None = None,
        damping: float = 0.05,
        singular_region: float = 0.05,
        damping_floor: float = 1e-4,
        posture_gain: float = 1.0,
        obstacle_gain: float = 2000.0,
        influence_distance: float = 0.05,
        obstacles: Sequence[str] | None = None,
    ) -> None:
        super().__init__(
            model, site=site, gain=gain, posture=posture, velocity_limit=velocity_limit
        )
        self.damping = check_number(damping, "damping [m]", strict=False)
        self.singular_region = check_number(singular_region, "singular_region [m]")
        self.damping_floor = check_number(damping_floor, "damping_floor [m]", strict=False)
        self.posture_gain = check_number(posture_gain, "posture_gain [1/s]", strict=False)
        self.obstacle_gain = check_number(obstacle_gain, "obstacle_gain", strict=False)
        self.influence_distance = check_number(influence_distance, "influence_distance [m]")
        self.clearance = ClearanceQuery(self.model, obstacles)
        self._jacp = np.zeros((3, self.nv))
        self._jacr = np.zeros((3, self.nv))

    def _dls(self, jac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The damped J⁺ = Jᵀ (J Jᵀ + λ² I)⁻¹ (variable damping, module docstring),
        computed as V diag(σ / (σ² + λ²)) Uᵀ, and the null-space projector N."""
        u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
        sigma_min = float(sigma[-1]) if sigma.size == jac.shape[0] else 0.0
        lam2 = self.damping_floor**2
        if sigma_min < self.singular_region:
            lam2 += self.damping**2 * (1.0 - (sigma_min / self.singular_region) ** 2)
        jpinv = (vt.T * (sigma / (sigma**2 + lam2))) @ u.T
        rank = int(np.count_nonzero(sigma > RANK_TOL * max(float(sigma[0]), 1e-300)))
        vr = vt[:rank]
        return jpinv, np.eye(jac.shape[1]) - vr.T @ vr

    def _velocity(
        self, q: np.ndarray, target: PathSample, dt: float, frozen: frozenset[int]
    ) -> tuple[np.ndarray, float, float]:
        model, data = self.model, self.data
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, self._jacp, self._jacr, self.site_id)
        error = target.position - data.site_xpos[self.site_id]
        position_error = float(np.linalg.norm(error))
        xdot = target.velocity + (0.5 * dt) * target.acceleration + self.gain * error
        jac = self._jacp
        orientation_error = 0.0
        if target.orientation is not None:
            rot = quat_error(target.orientation, data.site_xmat[self.site_id])
            orientation_error = float(np.linalg.norm(rot))
            jac = np.vstack((self._jacp, self._jacr))
            xdot = np.concatenate((xdot, self.gain * rot))
        qdot0 = -self.posture_gain * (q - self.posture)  # q̇_0, module docstring
        if self.obstacle_gain > 0.0 and len(self.clearance):
            push = self.clearance.repulsion(data, self.influence_distance, gain=self.obstacle_gain)
            qdot0 += push.gradient

        qdot = np.zeros(self.nv)
        free = np.array([j for j in range(self.nv) if j not in frozen], dtype=int)
        saturated = np.zeros(self.nv, dtype=bool)
        for _ in range(len(free) + 1):
            active = free[~saturated[free]]
            if active.size == 0:
                break
            task = xdot - jac[:, saturated] @ qdot[saturated]
            ja = jac[:, active]
            jpinv, null = self._dls(ja)
            qdot[active] = jpinv @ task + null @ qdot0[active]
            step = q[active] + qdot[active] * dt
            over = step > self.upper[active]
            under = step < self.lower[active]
            if not (over.any() or under.any()):
                break
            hit = active[over | under]
            bound = np.where(over, self.upper[active], self.lower[active])[over | under]
            qdot[hit] = (bound - q[hit]) / dt
            saturated[hit] = True
        with np.errstate(divide="ignore"):
            ratio = np.min(self.velocity_limit / np.abs(qdot)) if np.any(qdot) else np.inf
        if ratio < 1.0:
            qdot *= ratio
        return qdot, position_error, orientation_error
