"""Task metrics against hand-computed references: ISO 9283 AP/RP, RMSE and maximum
error, waypoint completion, and the arm's clearance to an obstacle."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from anat_mj.model.assemble import build_spec
from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.metrics import (
    attained_positions,
    completed,
    iso9283,
    min_obstacle_distance,
    tool_max_error,
    tool_rmse,
    tool_rmse_post_fault,
    waypoint_errors,
)
from anat_mj.task.obstacles import Sphere, add_to_spec
from anat_mj.task.path import ToolPath

TRIANGLE = np.array([[0.3, 0.0, 0.9], [0.33, 0.0, 0.9], [0.33, 0.04, 0.9]])


def test_iso9283_ap_and_rp_against_a_hand_computed_example():
    # Waypoint 0 commanded at the origin, attained over 4 cycles at x = 2, 0, 0, 0:
    #   barycentre (0.5, 0, 0), AP = 0.5; l = 1.5, 0.5, 0.5, 0.5, mean 0.75,
    #   S_l = sqrt((0.75² + 3 · 0.25²) / 3) = 0.5, RP = 0.75 + 3 · 0.5 = 2.25.
    # Waypoint 1 commanded at (1, 1, 1), attained four times at (1, 1, 2): AP = 1, RP = 0.
    commanded = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])
    attained = np.zeros((4, 2, 3))
    attained[0, 0] = [2.0, 0.0, 0.0]
    attained[:, 1] = [1.0, 1.0, 2.0]
    stats = iso9283(commanded, attained)
    np.testing.assert_allclose(stats.barycenter, [[0.5, 0, 0], [1, 1, 2]])
    np.testing.assert_allclose(stats.ap, [0.5, 1.0])
    np.testing.assert_allclose(stats.rp, [2.25, 0.0], atol=1e-15)


def test_iso9283_off_axis_example():
    # Three attained points (1,0,0), (0,1,0), (0,0,1) about the commanded origin:
    # x̄ = (1/3, 1/3, 1/3), AP = √3/3; all l_j = √6/3, S_l = 0, RP = √6/3.
    stats = iso9283(np.zeros((1, 3)), np.eye(3)[:, None, :])
    assert stats.ap[0] == pytest.approx(math.sqrt(3) / 3)
    assert stats.rp[0] == pytest.approx(math.sqrt(6) / 3)


def test_iso9283_single_cycle_has_no_repeatability():
    stats = iso9283(np.zeros((1, 3)), np.ones((1, 1, 3)))
    assert stats.ap[0] == pytest.approx(math.sqrt(3))
    assert math.isnan(stats.rp[0])


def test_iso9283_shape_is_checked():
    with pytest.raises(TaskDefinitionError, match="attained"):
        iso9283(np.zeros((2, 3)), np.zeros((3, 1, 3)))


def test_rmse_max_and_post_fault_error():
    ref = np.zeros((4, 3))
    tool = np.array([[3.0, 0, 0], [0, 4.0, 0], [0, 0, 0], [0, 0, 1.0]])
    t = np.array([0.0, 1.0, 2.0, 3.0])
    assert tool_rmse(tool, ref) == pytest.approx(math.sqrt((9 + 16 + 0 + 1) / 4))
    assert tool_max_error(tool, ref) == 4.0
    assert tool_rmse_post_fault(t, tool, ref, onset=2.0) == pytest.approx(math.sqrt(0.5))
    assert math.isnan(tool_rmse_post_fault(t, tool, ref, onset=None))
    assert math.isnan(tool_rmse_post_fault(t, tool, ref, onset=10.0))
    with pytest.raises(TaskDefinitionError, match="same shape"):
        tool_rmse(tool, ref[:3])


def _reference_run(path: ToolPath, dt: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0.0, path.duration + 0.5, dt)
    return t, path.positions(t)


def test_exact_tracking_attains_every_waypoint():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=3)
    t, tool = _reference_run(path)
    attained = attained_positions(t, tool, path)
    np.testing.assert_allclose(attained, np.broadcast_to(TRIANGLE, (3, 3, 3)), atol=1e-12)
    stats = iso9283(path.waypoints, attained)
    assert np.all(stats.ap < 1e-12) and np.all(stats.rp < 1e-12)
    assert completed(t, tool, path)


def test_completed_uses_the_stated_tolerance():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    t, tool = _reference_run(path)
    offset = tool + np.array([0.0, 0.0, 0.004])  # 4 mm off everywhere
    np.testing.assert_allclose(waypoint_errors(t, offset, path), 0.004, atol=1e-12)
    assert completed(t, offset, path)  # default 5 mm
    assert not completed(t, offset, path, tolerance=0.003)


def test_a_cycle_that_skips_a_waypoint_is_not_completed():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    t, tool = _reference_run(path)
    # in cycle 2 the tool stops half-way along segment 0 and stays there
    stuck = (t > 3.375) & (t < 6.0)
    tool = tool.copy()
    tool[stuck] = path.sample(3.375).position
    errors = waypoint_errors(t, tool, path)
    assert errors[0].max() < 1e-12
    assert errors[1, 1] > 0.01 and errors[1, 2] > 0.01
    assert not completed(t, tool, path)


def test_a_run_that_stopped_early_has_nan_attained_positions():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    t, tool = _reference_run(path)
    keep = t < 4.0
    attained = attained_positions(t[keep], tool[keep], path)
    assert np.isnan(attained[1, 0]).all() and np.isnan(attained[1, 2]).all()
    assert np.isfinite(attained[1, 1]).all()
    assert not completed(t[keep], tool[keep], path)


def test_min_obstacle_distance_against_the_arm_geometry():
    # At home (q1 = 0.9, straight along +x) link3's collision capsule (radius 0.03)
    # runs from x = 0.1828 to 0.3056 at z = 0.9; a sphere of radius 0.02 centred
    # 0.1 m beside its middle is 0.1 − 0.03 − 0.02 = 0.05 m away.
    spec = build_spec()
    add_to_spec(spec, [Sphere([0.2442, 0.1, 0.9], 0.02)])
    model = spec.compile()
    home = model.key_qpos[0][None, :]
    assert min_obstacle_distance(model, home) == pytest.approx(0.05, abs=1e-9)
    q = home.copy()
    q[0, 2] = 0.5  # q3 swings link3 towards +y: closer
    assert min_obstacle_distance(model, np.vstack([home, q])) < 0.05


def test_min_obstacle_distance_without_obstacles_is_infinite():
    model = build_spec().compile()
    assert min_obstacle_distance(model, model.key_qpos[:1]) == math.inf
    assert mujoco.MjData(model) is not None
