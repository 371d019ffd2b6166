"""Tool-site kinematics on MuJoCo, and the thesis's DH chain for checking it.

The controllers and references use :func:`tool_pose` and :func:`tool_jacobian`
(MuJoCo's own kinematics); :func:`dh_tool_pose` is the thesis's eq. 1.1 product
over DH table 1.3, kept for tests and docs.
"""

from __future__ import annotations

import mujoco
import numpy as np

from anat_mj.model.parameters import ModelParameters

__all__ = ["anat7_dh_table", "dh_tool_pose", "dh_transform", "tool_jacobian", "tool_pose"]

TOOL_SITE = "tool"


def _kinematics(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, site: str) -> int:
    """The id of ``site``, after ``data``'s kinematics at ``q``."""
    site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if site_id < 0:
        names = [model.site(i).name for i in range(model.nsite)]
        raise KeyError(f"site {site!r} not in the model; it has {names}")
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    return site_id


def tool_pose(
    model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, site: str = TOOL_SITE
) -> tuple[np.ndarray, np.ndarray]:
    """Forward kinematics of a site at joint positions ``q``.

    Args:
        model: The arm.
        data: Scratch data; its ``qpos`` is overwritten.
        q: Joint positions, shape (nq,), meters or radians.
        site: The site; the tool frame (DH frame 7 on the full arm) by default.

    Returns:
        (position (3,) [m], rotation matrix (3, 3)) in the world frame.
    """
    site_id = _kinematics(model, data, q, site)
    return data.site_xpos[site_id].copy(), data.site_xmat[site_id].reshape(3, 3).copy()


def tool_jacobian(
    model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, site: str = TOOL_SITE
) -> np.ndarray:
    """Geometric Jacobian of a site (``mj_jacSite``), shape (6, nv): rows 0-2
    translational [m/s per unit q̇], rows 3-5 rotational [rad/s per unit q̇]."""
    site_id = _kinematics(model, data, q, site)
    mujoco.mj_comPos(model, data)
    jac = np.zeros((6, model.nv))
    mujoco.mj_jacSite(model, data, jac[:3], jac[3:], site_id)
    return jac


def dh_transform(alpha: float, a: float, d: float, theta: float) -> np.ndarray:
    """Craig's (modified) DH transform from frame i-1 to frame i, eq. 1.1.

    The thesis prints alpha_{i-1} in the top-right entry; Craig's convention,
    which the thesis cites, has a_{i-1} there (see docs/thesis-deviations.md).
    """
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def anat7_dh_table(q: np.ndarray, p: ModelParameters | None = None) -> np.ndarray:
    """DH table 1.3 at joint positions q (7,): rows (alpha_{i-1}, a_{i-1}, d_i, theta_i)."""
    p = p or ModelParameters()
    L = p.link_length
    return np.array(
        [
            [0.0, 0.0, q[0], 0.0],
            [0.0, p.l1, 0.0, q[1]],
            [0.0, L, 0.0, q[2]],
            [0.0, L, 0.0, q[3]],
            [0.0, L, p.l2, q[4]],
            [np.pi / 2, p.l3, 0.0, q[5]],
            [-np.pi / 2, 0.0, -p.l4, q[6]],
        ]
    )


def dh_tool_pose(q: np.ndarray, p: ModelParameters | None = None) -> np.ndarray:
    """The 4x4 transform 0T7 of the thesis robot: the product of table 1.3's rows."""
    transform = np.eye(4)
    for alpha, a, d, theta in anat7_dh_table(q, p):
        transform = transform @ dh_transform(alpha, a, d, theta)
    return transform
