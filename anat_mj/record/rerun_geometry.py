"""MuJoCo geometry and kinematics as rerun entities.

Entity tree: one entity per MJCF body, nested like the bodies (``world/base/link1/...``);
each geom is a child ``<body>/<group>/<geom>`` (``visual`` for group 2, ``collision``
for group 3, ``group<k>`` otherwise) carrying a static geom-in-body transform and its
primitive. Body transforms are relative to the parent body, as rerun composes them
down the entity tree.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
import rerun as rr

__all__ = [
    "GeomEntity",
    "body_paths",
    "body_poses",
    "log_body_transforms",
    "log_geometry",
    "relative_poses",
]

GROUP_NAMES = {2: "visual", 3: "collision"}
#: Half thickness of a drawn plane [m] and the half size of an infinite one [m].
PLANE_HALF_THICKNESS, INFINITE_PLANE_HALF_SIZE = 1e-3, 2.0


@dataclass(frozen=True)
class GeomEntity:
    """A logged geom: its entity path, body id and the archetype holding its colour."""

    path: str
    body: int
    archetype: type
    rgba: np.ndarray


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int, fallback: str) -> str:
    name = mujoco.mj_id2name(model, obj, i)
    return rr.escape_entity_path_part(name) if name else f"{fallback}{i}"


def body_paths(model: mujoco.MjModel) -> list[str]:
    """Entity path of every body, mirroring the MJCF nesting (body 0 is ``world``)."""
    paths = ["world"]
    for b in range(1, model.nbody):
        parent = paths[model.body_parentid[b]]
        paths.append(f"{parent}/{_name(model, mujoco.mjtObj.mjOBJ_BODY, b, 'body')}")
    return paths


def _geom_rgba(model: mujoco.MjModel, g: int) -> np.ndarray:
    mat = model.geom_matid[g]
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
    return (np.clip(rgba, 0.0, 1.0) * 255).astype(np.uint8)


def _mesh(model: mujoco.MjModel, mesh_id: int) -> rr.Mesh3D:
    v0, nv = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
    f0, nf = model.mesh_faceadr[mesh_id], model.mesh_facenum[mesh_id]
    return rr.Mesh3D(
        vertex_positions=model.mesh_vert[v0 : v0 + nv],
        triangle_indices=model.mesh_face[f0 : f0 + nf],
    )


def _primitive(model: mujoco.MjModel, g: int) -> rr.AsComponents | None:
    """The geom as a rerun primitive in its own frame (no colour: colours are temporal)."""
    size, kind = model.geom_size[g], model.geom_type[g]
    t = mujoco.mjtGeom
    if kind == t.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], fill_mode="solid")
    if kind == t.mjGEOM_CAPSULE:
        return rr.Capsules3D(
            lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]]
        )
    if kind == t.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], fill_mode="solid")
    if kind == t.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], fill_mode="solid")
    if kind == t.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], fill_mode="solid")
    if kind == t.mjGEOM_PLANE:
        half = [s if s > 0 else INFINITE_PLANE_HALF_SIZE for s in size[:2]]
        return rr.Boxes3D(half_sizes=[[*half, PLANE_HALF_THICKNESS]], fill_mode="solid")
    if kind == t.mjGEOM_MESH and model.geom_dataid[g] >= 0:
        return _mesh(model, model.geom_dataid[g])
    return None  # heightfields and SDFs are not drawn


def log_geometry(model: mujoco.MjModel, rec: rr.RecordingStream) -> list[GeomEntity]:
    """Log every drawable geom once, static, under its body's entity.

    Returns:
        The logged geoms, for the temporal colours.
    """
    paths = body_paths(model)
    rr.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True, recording=rec)
    logged = []
    for g in range(model.ngeom):
        prim = _primitive(model, g)
        if prim is None:
            continue
        body = int(model.geom_bodyid[g])
        group = GROUP_NAMES.get(int(model.geom_group[g]), f"group{model.geom_group[g]}")
        path = f"{paths[body]}/{group}/{_name(model, mujoco.mjtObj.mjOBJ_GEOM, g, 'geom')}"
        quat = model.geom_quat[g]
        pose = rr.Transform3D(
            translation=model.geom_pos[g], quaternion=rr.Quaternion(xyzw=[*quat[1:], quat[0]])
        )
        rr.log(path, pose, prim, static=True, recording=rec)
        logged.append(GeomEntity(path, body, type(prim), _geom_rgba(model, g)))
    return logged


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) wxyz quaternions."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def body_poses(
    model: mujoco.MjModel, q: Mapping[str, np.ndarray], rows: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """World poses of every body at the selected rows, by ``mj_kinematics``.

    Args:
        model: The true model.
        q: Joint name → position column [rad or m] (1-DOF joints).
        rows: Row indices to evaluate.

    Returns:
        ``xpos`` (len(rows), nbody, 3) [m] and ``xquat`` (len(rows), nbody, 4) wxyz.
    """
    data = mujoco.MjData(model)
    adr = [(model.jnt_qposadr[model.joint(name).id], col) for name, col in q.items()]
    xpos = np.empty((len(rows), model.nbody, 3))
    xquat = np.empty((len(rows), model.nbody, 4))
    for k, row in enumerate(rows):
        for a, col in adr:
            data.qpos[a] = col[row]
        mujoco.mj_kinematics(model, data)
        xpos[k], xquat[k] = data.xpos, data.xquat
    return xpos, xquat


def relative_poses(
    model: mujoco.MjModel, xpos: np.ndarray, xquat: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each body's pose in its parent's frame: translation [m] and xyzw quaternion."""
    parent = model.body_parentid
    conj = xquat[:, parent] * np.array([1.0, -1.0, -1.0, -1.0])
    rel_q = _quat_mul(conj, xquat)
    d = xpos - xpos[:, parent]
    # rotate d by the conjugate of the parent's rotation: v' = v + 2w(u×v) + 2u×(u×v)
    w, u = conj[..., :1], conj[..., 1:]
    uv = np.cross(u, d)
    rel_t = d + 2 * w * uv + 2 * np.cross(u, uv)
    return rel_t, np.concatenate([rel_q[..., 1:], rel_q[..., :1]], axis=-1)


def log_body_transforms(
    model: mujoco.MjModel,
    rec: rr.RecordingStream,
    times: np.ndarray,
    q: Mapping[str, np.ndarray],
    rows: np.ndarray,
) -> None:
    """Body transforms: static for bodies without joints, else one column per body.

    Args:
        model: The true model.
        rec: The recording.
        times: Simulated time of every row [s].
        q: Joint name → position column.
        rows: The decimated rows at which poses are logged.
    """
    paths = body_paths(model)
    xpos, xquat = body_poses(model, q, rows)
    rel_t, rel_q = relative_poses(model, xpos, xquat)
    index = [rr.TimeColumn("sim_time", duration=times[rows])]
    for b in range(1, model.nbody):
        if model.body_jntnum[b] == 0:
            pose = rr.Transform3D(
                translation=rel_t[0, b], quaternion=rr.Quaternion(xyzw=rel_q[0, b])
            )
            rr.log(paths[b], pose, static=True, recording=rec)
            continue
        cols = rr.Transform3D.columns(translation=rel_t[:, b], quaternion=rel_q[:, b])
        rr.send_columns(paths[b], indexes=index, columns=cols, recording=rec)
