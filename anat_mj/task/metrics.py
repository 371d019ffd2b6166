"""Task-space figures of a run: tool tracking error, waypoint completion, ISO 9283
pose accuracy (AP) and repeatability (RP), and the arm's clearance to obstacles.

All inputs are plain arrays of the *true* tool positions (read from the plant by the
recorder after the run) and the reference; distances are in metres.

ISO 9283 (§7.2.1, §7.2.2), per commanded position ``x_c`` over ``n`` cycles with
attained positions ``x_j``:

- barycentre ``x̄ = (1/n) Σ x_j``; pose accuracy ``AP = ‖x̄ − x_c‖``;
- ``l_j = ‖x_j − x̄‖``, ``l̄ = (1/n) Σ l_j``, ``S_l = sqrt(Σ (l_j − l̄)² / (n − 1))``;
  pose repeatability ``RP = l̄ + 3 S_l`` (NaN for a single cycle).

The attained position of a visit is the tool position at the time the path reaches
the waypoint (:attr:`ToolPath.waypoint_times`, where the quintic law brings the
reference to rest), linearly interpolated between samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

import mujoco
import numpy as np

from anat_mj.task.clearance import ClearanceQuery
from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.path import ToolPath

__all__ = [
    "DEFAULT_COMPLETION_TOLERANCE",
    "PoseStatistics",
    "attained_positions",
    "completed",
    "iso9283",
    "min_obstacle_distance",
    "tool_max_error",
    "tool_rmse",
    "tool_rmse_post_fault",
    "waypoint_errors",
]

#: Default tolerance of :func:`completed` [m].
DEFAULT_COMPLETION_TOLERANCE = 5e-3


def _positions(values: np.ndarray, what: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim != 2 or array.shape[1] != 3:
        raise TaskDefinitionError(f"{what}: expected shape (m, 3) [m], got {array.shape}")
    return array


def _errors(tool: np.ndarray, tool_ref: np.ndarray) -> np.ndarray:
    tool = _positions(tool, "tool")
    tool_ref = _positions(tool_ref, "tool_ref")
    if tool.shape != tool_ref.shape:
        raise TaskDefinitionError(
            f"tool and tool_ref: expected the same shape, got {tool.shape} and {tool_ref.shape}"
        )
    return np.linalg.norm(tool - tool_ref, axis=1)


def _rms(errors: np.ndarray) -> float:
    return float(np.sqrt(np.mean(errors**2))) if errors.size else float("nan")


def tool_rmse(tool: np.ndarray, tool_ref: np.ndarray) -> float:
    """Root mean square of the tool position error ‖p − p_ref‖ over the samples [m];
    ``tool`` and ``tool_ref`` of shape (m, 3). NaN when m = 0."""
    return _rms(_errors(tool, tool_ref))


def tool_max_error(tool: np.ndarray, tool_ref: np.ndarray) -> float:
    """Largest tool position error over the samples [m]; NaN when m = 0."""
    errors = _errors(tool, tool_ref)
    return float(errors.max()) if errors.size else float("nan")


def tool_rmse_post_fault(
    t: np.ndarray, tool: np.ndarray, tool_ref: np.ndarray, onset: float | None
) -> float:
    """:func:`tool_rmse` over the samples with ``t >= onset`` [m]; NaN without a
    fault (``onset`` None) or without samples after it."""
    if onset is None:
        return float("nan")
    t = np.asarray(t, dtype=float)
    errors = _errors(tool, tool_ref)
    if t.shape != errors.shape:
        raise TaskDefinitionError(f"t: expected shape {errors.shape}, got {t.shape}")
    return _rms(errors[t >= onset])


def attained_positions(t: np.ndarray, tool: np.ndarray, path: ToolPath) -> np.ndarray:
    """Tool position at each waypoint visit, shape (cycles, k, 3) [m]: interpolated at
    :attr:`ToolPath.waypoint_times`; NaN for visits after the last sample (a run that
    stopped early)."""
    t = np.asarray(t, dtype=float)
    tool = _positions(tool, "tool")
    if t.shape != (len(tool),) or t.size == 0:
        raise TaskDefinitionError(f"t: expected shape ({len(tool)},) with m > 0, got {t.shape}")
    times = path.waypoint_times
    attained = np.stack([np.interp(times, t, tool[:, axis]) for axis in range(3)], axis=-1)
    attained[times > t[-1] + 1e-9] = np.nan
    return attained


def waypoint_errors(t: np.ndarray, tool: np.ndarray, path: ToolPath) -> np.ndarray:
    """For each visit (cycle c, waypoint j), the closest the tool came to waypoint j
    during the visit's window, shape (cycles, k) [m]; inf when the window has no sample.

    The window of a visit at time ``t_v`` runs from the middle of the segment that
    arrives at it to the middle of the segment that leaves it (to the end of the
    recording after the path's last visit)."""
    t = np.asarray(t, dtype=float)
    tool = _positions(tool, "tool")
    if t.shape != (len(tool),):
        raise TaskDefinitionError(f"t: expected shape ({len(tool)},), got {t.shape}")
    times = path.waypoint_times
    flat = np.unique(np.concatenate(([0.0], times.ravel())))
    errors = np.full(times.shape, np.inf)
    for (c, j), visit in np.ndenumerate(times):
        k = int(np.searchsorted(flat, visit))
        lo = 0.5 * (flat[k - 1] + visit) if k > 0 else visit
        hi = 0.5 * (visit + flat[k + 1]) if k + 1 < len(flat) else np.inf
        inside = (t >= lo) & (t <= hi)
        if inside.any():
            distance = np.linalg.norm(tool[inside] - path.waypoints[j], axis=1)
            errors[c, j] = float(distance.min())
    return errors


def completed(
    t: np.ndarray,
    tool: np.ndarray,
    path: ToolPath,
    tolerance: float = DEFAULT_COMPLETION_TOLERANCE,
) -> bool:
    """Whether the tool reached every waypoint of every cycle within ``tolerance`` [m]
    (5 mm by default), each in its own visit window (:func:`waypoint_errors`)."""
    if not tolerance > 0.0:
        raise TaskDefinitionError(f"tolerance: expected a value > 0 [m], got {tolerance!r}")
    return bool(np.all(waypoint_errors(t, tool, path) <= tolerance))


class PoseStatistics(NamedTuple):
    """ISO 9283 figures per commanded position (module docstring).

    Attributes
    ----------
    ap : ndarray, shape (k,)
        Pose accuracy AP [m].
    rp : ndarray, shape (k,)
        Pose repeatability RP [m]; NaN with fewer than 2 cycles.
    barycenter : ndarray, shape (k, 3)
        x̄ of the attained positions [m].
    """

    ap: np.ndarray
    rp: np.ndarray
    barycenter: np.ndarray


def iso9283(commanded: np.ndarray, attained: np.ndarray) -> PoseStatistics:
    """AP and RP of attained positions (n, k, 3) (cycle, waypoint, xyz) against the
    commanded positions (k, 3) [m]; visits that are NaN are left out per waypoint."""
    commanded = _positions(commanded, "commanded")
    attained = np.asarray(attained, dtype=float)
    if attained.ndim != 3 or attained.shape[1:] != commanded.shape:
        raise TaskDefinitionError(
            f"attained: expected shape (n, {len(commanded)}, 3), got {attained.shape}"
        )
    k = len(commanded)
    ap, rp, bary = np.full(k, np.nan), np.full(k, np.nan), np.full((k, 3), np.nan)
    for j in range(k):
        points = attained[:, j]
        points = points[np.all(np.isfinite(points), axis=1)]
        if len(points) == 0:
            continue
        bary[j] = points.mean(axis=0)
        ap[j] = np.linalg.norm(bary[j] - commanded[j])
        if len(points) >= 2:
            lengths = np.linalg.norm(points - bary[j], axis=1)
            rp[j] = lengths.mean() + 3.0 * lengths.std(ddof=1)
    return PoseStatistics(ap=ap, rp=rp, barycenter=bary)


def min_obstacle_distance(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    obstacles: Sequence[str] | None = None,
    distmax: float = 1.0,
) -> float:
    """Smallest signed distance [m] between the arm's collision geoms and the
    obstacle geoms over the joint positions ``qpos`` (m, nq) (e.g. the true ``q``
    columns); ``inf`` without obstacles, capped at ``distmax``. Negative is a
    penetration."""
    qpos = np.asarray(qpos, dtype=float)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise TaskDefinitionError(f"qpos: expected shape (m, {model.nq}), got {qpos.shape}")
    query = ClearanceQuery(model, obstacles)
    if not len(query):
        return float("inf")
    data = mujoco.MjData(model)
    best = float("inf")
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        best = min(best, float(query.distances(data, distmax).min()))
    return best
