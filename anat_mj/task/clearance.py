"""Clearance between the arm's collision geoms and the obstacles, and its gradient.

Used by the pseudo-inverse solver (a repulsive null-space term), by the mink solver
(the geom pairs of its collision limit) and by :func:`anat_mj.task.metrics.min_obstacle_distance`.
Distances come from ``mujoco.mj_geomDistance``: signed, negative when penetrating [m].
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import mujoco
import numpy as np

from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.obstacles import OBSTACLE_PREFIX

__all__ = ["Clearance", "ClearanceQuery", "arm_geoms", "obstacle_geoms"]


def _is_obstacle(model: mujoco.MjModel, geom: int) -> bool:
    return (model.geom(geom).name or "").startswith(OBSTACLE_PREFIX)


def obstacle_geoms(model: mujoco.MjModel, names: Sequence[str] | None = None) -> np.ndarray:
    """Ids of the obstacle geoms: those named in ``names``, or every geom whose name
    starts with ``obstacle_`` when None."""
    if names is None:
        return np.array([i for i in range(model.ngeom) if _is_obstacle(model, i)], dtype=int)
    ids = []
    for name in names:
        gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        if gid < 0:
            raise TaskDefinitionError(f"obstacle geom {name!r} not in the model")
        ids.append(gid)
    return np.array(ids, dtype=int)


def arm_geoms(model: mujoco.MjModel) -> np.ndarray:
    """Ids of the arm's collision geoms on moving bodies (``contype`` or
    ``conaffinity`` non-zero, body not welded to the world, not an obstacle)."""
    ids = [
        i
        for i in range(model.ngeom)
        if not _is_obstacle(model, i)
        and (model.geom_contype[i] or model.geom_conaffinity[i])
        and model.body_weldid[model.geom_bodyid[i]] != 0
    ]
    return np.array(ids, dtype=int)


def _pairs(model: mujoco.MjModel, arm: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    pairs = [
        (a, o)
        for a in arm
        for o in obstacles
        if (model.geom_contype[a] & model.geom_conaffinity[o])
        or (model.geom_contype[o] & model.geom_conaffinity[a])
    ]
    return np.array(pairs, dtype=int).reshape(-1, 2)


class Clearance(NamedTuple):
    """The closest arm-obstacle pair.

    Attributes
    ----------
    distance : float
        Signed distance [m]; ``inf`` when there are no pairs or none within range.
    arm_geom, obstacle_geom : int
        Geom ids of the pair (-1 when none).
    gradient : ndarray, shape (nv,)
        ∂distance/∂q [m per unit q] (zeros when none).
    """

    distance: float
    arm_geom: int
    obstacle_geom: int
    gradient: np.ndarray


class ClearanceQuery:
    """Distances between arm and obstacle geoms on a model and data of its caller.

    Parameters
    ----------
    model : mujoco.MjModel
        The model that holds the obstacles (e.g. the solver's nominal model).
    obstacle_names : sequence of str, optional
        Obstacle geoms; every ``obstacle_*`` geom when None.
    """

    def __init__(self, model: mujoco.MjModel, obstacle_names: Sequence[str] | None = None):
        self.model = model
        self.arm = arm_geoms(model)
        self.obstacles = obstacle_geoms(model, obstacle_names)
        self.pairs = _pairs(model, self.arm, self.obstacles)
        self._fromto = np.zeros(6)
        self._jac = np.zeros((3, model.nv))

    def __len__(self) -> int:
        return len(self.pairs)

    def distances(self, data: mujoco.MjData, distmax: float = 10.0) -> np.ndarray:
        """Signed distance of every pair, shape (npairs,) [m], capped at ``distmax``.
        ``data`` must hold the current kinematics (``mj_kinematics``)."""
        out = np.empty(len(self.pairs))
        for k, (a, o) in enumerate(self.pairs):
            out[k] = mujoco.mj_geomDistance(self.model, data, a, o, distmax, self._fromto)
        return out

    def closest(self, data: mujoco.MjData, distmax: float = 10.0) -> Clearance:
        """The closest pair within ``distmax`` and its distance gradient."""
        return self.repulsion(data, distmax, gain=None)

    def repulsion(self, data: mujoco.MjData, influence: float, gain: float | None) -> Clearance:
        """Closest pair, with ``gradient`` either ∂d/∂q of the closest pair
        (``gain=None``) or the sum over pairs closer than ``influence`` [m] of
        ``gain * (influence - d) * ∂d/∂q`` (the negative gradient of the potential
        ``gain/2 * (influence - d)^2``), a repulsive joint velocity."""
        model = self.model
        best, best_pair = np.inf, (-1, -1)
        total = np.zeros(model.nv)
        best_grad = np.zeros(model.nv)
        for a, o in self.pairs:
            d = mujoco.mj_geomDistance(model, data, a, o, influence, self._fromto)
            if d >= influence:
                continue
            grad = self._gradient(data, a, d)
            if gain is not None:
                total += gain * (influence - d) * grad
            if d < best:
                best, best_pair, best_grad = d, (int(a), int(o)), grad
        gradient = best_grad if gain is None else total
        return Clearance(float(best), best_pair[0], best_pair[1], gradient)

    def _gradient(self, data: mujoco.MjData, arm_geom: int, distance: float) -> np.ndarray:
        """∂d/∂q from the witness points: n̂ᵀ J_p(point on the arm geom), n̂ the unit
        vector from the obstacle's witness point to the arm's (outward normal)."""
        fromto = self._fromto
        arm_point, obstacle_point = fromto[:3], fromto[3:]
        normal = arm_point - obstacle_point
        norm = float(np.linalg.norm(normal))
        if norm < 1e-12:
            return np.zeros(self.model.nv)
        normal = normal / norm
        if distance < 0.0:
            normal = -normal  # penetrating: the witness points are crossed over
        mujoco.mj_jac(
            self.model, data, self._jac, None, arm_point, self.model.geom_bodyid[arm_geom]
        )
        return normal @ self._jac
