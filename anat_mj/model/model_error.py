"""The nominal model's mismatch against the plant (the uncertainty Δ of eq. 4.8).

The nominal model is built from the same modules as the plant, then each moving
body's mass and inertia and each joint's damping and friction loss is scaled by
its own factor. Factors are 1 + e, or drawn uniformly in [1 − e, 1 + e] from the
run's generator when ``random`` is set.
"""

from __future__ import annotations

import mujoco
import numpy as np

__all__ = ["apply_model_error"]


def _factors(size: int, error: float, random: bool, rng: np.random.Generator) -> np.ndarray:
    if random:
        return rng.uniform(1.0 - error, 1.0 + error, size)
    return np.full(size, 1.0 + error)


def apply_model_error(
    model: mujoco.MjModel,
    *,
    mass: float,
    inertia: float,
    damping: float,
    friction: float,
    random: bool,
    rng: np.random.Generator,
) -> mujoco.MjModel:
    """Scale a (private) model's parameters in place and return it.

    Args:
        model: A freshly built model, not shared with the plant.
        mass, inertia, damping, friction: Relative errors e in [0, 1).
        random: Draw each factor in [1 − e, 1 + e]; else use 1 + e.
        rng: The generator the factors are drawn from.
    """
    moving = np.flatnonzero(model.body_dofnum > 0)
    # The static base's mass never enters the dynamics; only moving bodies matter.
    scale_m = _factors(moving.size, mass, random, rng)
    scale_i = _factors(moving.size, inertia, random, rng)
    model.body_mass[moving] *= scale_m
    model.body_inertia[moving] *= scale_i[:, None]
    model.dof_damping[:] *= _factors(model.nv, damping, random, rng)
    model.dof_frictionloss[:] *= _factors(model.nv, friction, random, rng)
    data = mujoco.MjData(model)
    mujoco.mj_setConst(model, data)
    return model
