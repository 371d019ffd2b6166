"""ToolPath: arc length, duration and waypoint times analytically; the quintic timing
law (rest at waypoints, continuity at corners, bounded acceleration); validation."""

from __future__ import annotations

import numpy as np
import pytest

from anat_mj.errors import AnatError
from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.path import ToolPath, quintic

# A 3-4-5 right triangle [m]: segments 0.03, 0.04, 0.05 (closing), arc length 0.12.
TRIANGLE = np.array([[0.3, 0.0, 0.9], [0.33, 0.0, 0.9], [0.33, 0.04, 0.9]])


def test_arc_length_duration_and_waypoint_times_of_a_closed_triangle():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    np.testing.assert_allclose(path.segment_lengths, [0.03, 0.04, 0.05], atol=1e-15)
    assert path.arc_length == pytest.approx(0.12, abs=1e-15)
    assert path.cycle_duration == pytest.approx(3.0, abs=1e-12)
    assert path.duration == pytest.approx(6.0, abs=1e-12)
    # waypoint 1 after 0.03/0.04 s, 2 after (0.03+0.04)/0.04, 0 on its return at 3 s.
    np.testing.assert_allclose(path.waypoint_times, [[3.0, 0.75, 1.75], [6.0, 3.75, 4.75]])


def test_open_path_reaches_its_last_waypoint_and_rests_there():
    path = ToolPath(TRIANGLE, speed=0.02, closed=False)
    assert path.arc_length == pytest.approx(0.07)
    np.testing.assert_allclose(path.waypoint_times, [[0.0, 1.5, 3.5]])
    end = path.sample(path.duration + 1.0)
    np.testing.assert_allclose(end.position, TRIANGLE[2])
    assert np.all(end.velocity == 0.0) and end.waypoint_index == 2


def test_samples_at_waypoints_are_the_waypoints_at_rest():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    for c in range(2):
        for j in range(3):
            sample = path.sample(path.waypoint_times[c, j])
            np.testing.assert_allclose(sample.position, TRIANGLE[j], atol=1e-12)
            np.testing.assert_allclose(sample.velocity, 0.0, atol=1e-12)
            np.testing.assert_allclose(sample.acceleration, 0.0, atol=1e-9)


def test_mid_segment_is_the_midpoint_at_peak_speed_15_over_8():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    sample = path.sample(0.375)  # middle of segment 0 (0.75 s)
    np.testing.assert_allclose(sample.position, [0.315, 0.0, 0.9], atol=1e-12)
    np.testing.assert_allclose(sample.velocity, [0.04 * 15 / 8, 0.0, 0.0], atol=1e-12)
    assert sample.waypoint_index == 1 and sample.cycle == 0
    assert path.sample(3.0 + 0.375).cycle == 1


def test_velocity_and_acceleration_continuous_at_corners():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    eps = 1e-7
    for corner in path.waypoint_times.ravel()[:-1]:
        before, after = path.sample(corner - eps), path.sample(corner + eps)
        assert np.linalg.norm(after.velocity - before.velocity) < 1e-9
        assert np.linalg.norm(after.acceleration - before.acceleration) < 1e-5


def test_velocity_and_acceleration_are_the_derivatives_of_position():
    path = ToolPath(TRIANGLE, speed=0.04, cycles=2)
    h = 1e-6
    for t in np.linspace(0.01, path.duration - 0.01, 37):
        a, b = path.sample(t - h), path.sample(t + h)
        mid = path.sample(t)
        np.testing.assert_allclose((b.position - a.position) / (2 * h), mid.velocity, atol=1e-7)
        np.testing.assert_allclose(
            (b.velocity - a.velocity) / (2 * h), mid.acceleration, atol=2e-5
        )  # jerk * h across a corner, where the direction turns


def test_peak_acceleration_is_that_of_the_quintic_law_on_the_shortest_segment():
    path = ToolPath(TRIANGLE, speed=0.04)
    times = np.linspace(0.0, path.duration, 30001)
    peak = max(np.linalg.norm(path.sample(t).acceleration) for t in times)
    # 10/sqrt(3) L / T^2 = 5.77 speed^2 / L: largest on the shortest segment (0.03 m).
    assert peak == pytest.approx(10 / np.sqrt(3) * 0.04**2 / 0.03, rel=1e-4)


def test_a_non_finite_time_is_refused():
    with pytest.raises(TaskDefinitionError, match="finite time"):
        ToolPath(TRIANGLE, speed=0.04).sample(float("nan"))


def test_quintic_law_end_values():
    assert quintic(0.0) == (0.0, 0.0, 0.0)
    s, ds, dds = quintic(1.0)
    assert (s, ds, dds) == (1.0, 0.0, 0.0)
    assert quintic(0.5)[1] == pytest.approx(15 / 8)


def test_orientation_is_normalised_and_carried_by_samples():
    quat = [1.0, 0.0, 0.0, 1e-8]
    path = ToolPath(TRIANGLE, speed=0.04, orientation=quat)
    assert path.sample(0.1).orientation is path.orientation
    assert np.linalg.norm(path.orientation) == pytest.approx(1.0, abs=1e-15)
    assert ToolPath(TRIANGLE, speed=0.04).sample(0.1).orientation is None


def test_waypoints_are_read_only_copies():
    points = TRIANGLE.copy()
    path = ToolPath(points, speed=0.04)
    points[0, 0] = 9.0
    assert path.waypoints[0, 0] == 0.3
    with pytest.raises(ValueError):
        path.waypoints[0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"waypoints": [[0, 0, 0]], "speed": 0.1}, "k >= 2"),
        ({"waypoints": [[0, 0], [1, 1]], "speed": 0.1}, "shape"),
        ({"waypoints": [[0, 0, 0], [0, 0, np.nan]], "speed": 0.1}, "finite"),
        ({"waypoints": "abc", "speed": 0.1}, "waypoints"),
        ({"waypoints": TRIANGLE, "speed": 0.0}, "speed"),
        ({"waypoints": TRIANGLE, "speed": -1.0}, "speed"),
        ({"waypoints": TRIANGLE, "speed": True}, "speed"),
        ({"waypoints": TRIANGLE, "speed": 0.1, "cycles": 0}, "cycles"),
        ({"waypoints": TRIANGLE, "speed": 0.1, "cycles": 1.5}, "cycles"),
        ({"waypoints": TRIANGLE, "speed": 0.1, "cycles": 2, "closed": False}, "open path"),
        ({"waypoints": [[0, 0, 0], [0, 0, 0], [1, 0, 0]], "speed": 0.1}, "zero length"),
        ({"waypoints": [[0, 0, 0], [1, 0, 0], [0, 0, 0]], "speed": 0.1}, "return to waypoint 0"),
        ({"waypoints": TRIANGLE, "speed": 0.1, "orientation": [1, 1, 0, 0]}, "unit"),
        ({"waypoints": TRIANGLE, "speed": 0.1, "orientation": [1, 0, 0]}, "quaternion"),
    ],
)
def test_invalid_paths_are_refused_with_what_was_received(kwargs, message):
    with pytest.raises(TaskDefinitionError, match=message) as info:
        ToolPath(**kwargs)
    assert isinstance(info.value, AnatError)
