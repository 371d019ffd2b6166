"""A tool path: Cartesian waypoints of the ``tool`` site, timed segment by segment.

Timing law
----------
Each straight segment ``i`` (length ``L_i`` [m]) is traversed with the quintic
rest-to-rest time scaling

.. math:: s(u) = 10u^3 - 15u^4 + 6u^5, \\quad u = (t - t_i) / T_i \\in [0, 1],

so position, velocity and acceleration are continuous everywhere and the tool stops
(velocity and acceleration zero) at every waypoint. A constant speed along a polygon
would need an infinite acceleration at each corner; the quintic law keeps the
acceleration bounded (peak ``10/√3 L_i / T_i² = 5.77 speed² / L_i``: short segments
accelerate hardest) and gives ISO 9283 what it measures:
the pose attained where the robot comes to rest. ``speed`` is the *mean* speed along
each segment, ``T_i = L_i / speed``, so a cycle lasts ``arc length / speed``; the peak
speed is ``15/8 speed`` at mid-segment.

A path is closed by default: each cycle visits waypoints ``0 .. k-1`` and returns to
waypoint 0 along a closing segment. An open path (``closed=False``) ends at its last
waypoint and runs one cycle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from anat_mj.errors import quote
from anat_mj.task.errors import TaskDefinitionError, check_number

__all__ = ["PathSample", "ToolPath", "quintic"]

#: Tolerance on a quaternion's norm before it is refused as not unit [-].
QUAT_NORM_TOL = 1e-6
#: Shortest segment accepted [m].
MIN_SEGMENT_LENGTH = 1e-9


class PathSample(NamedTuple):
    """The reference at one instant.

    Attributes
    ----------
    t : float
        Time [s].
    position : ndarray, shape (3,)
        Tool-site position in the world frame [m].
    velocity : ndarray, shape (3,)
        Its time derivative [m/s].
    acceleration : ndarray, shape (3,)
        Its second time derivative [m/s²].
    orientation : ndarray, shape (4,), or None
        Unit quaternion (w, x, y, z) of the tool frame to hold, or None (position only).
    waypoint_index : int
        The waypoint the current segment ends at (the next to be reached); after the
        end of the path, the last one reached.
    cycle : int
        The current cycle, 0-based.
    """

    t: float
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    orientation: np.ndarray | None
    waypoint_index: int
    cycle: int


def quintic(u: float) -> tuple[float, float, float]:
    """The rest-to-rest quintic ``s(u)`` and its derivatives ``s'(u)``, ``s''(u)``,
    for ``u`` in [0, 1] (clipped outside)."""
    u = min(max(u, 0.0), 1.0)
    u2 = u * u
    s = u2 * u * (10.0 - 15.0 * u + 6.0 * u2)
    ds = 30.0 * u2 * (1.0 - u) ** 2
    dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u)
    return s, ds, dds


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class ToolPath:
    """Waypoints of the tool site, traversed ``cycles`` times at mean speed ``speed``.

    Parameters
    ----------
    waypoints : array_like, shape (k, 3)
        Tool-site positions in the world frame [m], k ≥ 2, finite, consecutive ones
        distinct (and, for a closed path, the last distinct from the first).
    speed : float
        Mean speed along every segment [m/s], > 0 (peak 15/8 of it, module docstring).
    cycles : int
        Number of traversals, ≥ 1; a closed path returns to waypoint 0 each cycle.
    orientation : array_like, shape (4,), optional
        Unit quaternion (w, x, y, z) of the tool frame to hold along the path, or None
        to track the position only.
    closed : bool
        Close the polygon with a segment from the last waypoint back to the first.
        An open path runs one cycle only.

    Raises
    ------
    TaskDefinitionError
        On any invalid value; the message shows what was received.
    """

    waypoints: np.ndarray
    speed: float
    cycles: int = 1
    orientation: np.ndarray | None = None
    closed: bool = True
    _starts: np.ndarray = field(init=False, repr=False)
    _durations: np.ndarray = field(init=False, repr=False)
    _deltas: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        try:
            points = np.array(self.waypoints, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TaskDefinitionError(
                f"waypoints: expected a (k, 3) array of numbers [m], got {quote(self.waypoints)}"
            ) from exc
        if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 2:
            raise TaskDefinitionError(
                f"waypoints: expected shape (k, 3) with k >= 2 [m], got shape {points.shape}"
            )
        if not np.all(np.isfinite(points)):
            raise TaskDefinitionError(f"waypoints: expected finite values, got {quote(points)}")
        speed = check_number(self.speed, "speed", unit=" [m/s]")
        cycles = self.cycles
        if isinstance(cycles, bool) or not isinstance(cycles, (int, np.integer)) or cycles < 1:
            raise TaskDefinitionError(f"cycles: expected an integer >= 1, got {quote(cycles)}")
        if not isinstance(self.closed, bool):
            raise TaskDefinitionError(f"closed: expected a boolean, got {quote(self.closed)}")
        if not self.closed and cycles != 1:
            raise TaskDefinitionError(
                f"cycles: an open path (closed=False) runs once, got cycles={cycles}; "
                "close it to repeat it"
            )
        ends = np.roll(points, -1, axis=0) if self.closed else points[1:]
        deltas = ends - points[: len(ends)]
        lengths = np.linalg.norm(deltas, axis=1)
        short = np.flatnonzero(lengths < MIN_SEGMENT_LENGTH)
        if short.size:
            i = int(short[0])
            j = (i + 1) % len(points)
            hint = " (a closed path adds the return to waypoint 0 itself)" if j == 0 else ""
            raise TaskDefinitionError(
                f"waypoints: segment {i} -> {j} has zero length: {points[i].tolist()} "
                f"repeated{hint}"
            )
        durations = lengths / speed
        starts = np.concatenate(([0.0], np.cumsum(durations)[:-1]))
        object.__setattr__(self, "waypoints", _readonly(points))
        object.__setattr__(self, "speed", speed)
        object.__setattr__(self, "cycles", int(cycles))
        object.__setattr__(self, "orientation", self._validated_orientation())
        object.__setattr__(self, "_starts", _readonly(starts))
        object.__setattr__(self, "_durations", _readonly(durations))
        object.__setattr__(self, "_deltas", _readonly(deltas))

    def _validated_orientation(self) -> np.ndarray | None:
        if self.orientation is None:
            return None
        try:
            quat = np.array(self.orientation, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TaskDefinitionError(
                f"orientation: expected a unit quaternion (w, x, y, z), got "
                f"{quote(self.orientation)}"
            ) from exc
        if quat.shape != (4,) or not np.all(np.isfinite(quat)):
            raise TaskDefinitionError(
                f"orientation: expected a unit quaternion (w, x, y, z), got {quote(quat)}"
            )
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > QUAT_NORM_TOL:
            raise TaskDefinitionError(
                f"orientation: expected a unit quaternion, got norm {norm:.9g} ({quat.tolist()})"
            )
        return _readonly(quat / norm)

    # Geometry and timing -------------------------------------------------------------

    @property
    def segment_lengths(self) -> np.ndarray:
        """Length of each segment of one cycle [m], shape (k,) closed or (k-1,) open."""
        return self._durations * self.speed

    @property
    def arc_length(self) -> float:
        """Length of one cycle [m]."""
        return float(self._durations.sum() * self.speed)

    @property
    def cycle_duration(self) -> float:
        """Time of one cycle [s]: ``arc_length / speed``."""
        return float(self._durations.sum())

    @property
    def duration(self) -> float:
        """Time of the whole path [s]: ``cycles * cycle_duration``."""
        return self.cycles * self.cycle_duration

    @property
    def waypoint_times(self) -> np.ndarray:
        """When each waypoint is reached, shape (cycles, k) [s].

        Entry ``[c, j]`` is the time waypoint ``j`` is reached in cycle ``c``. On a
        closed path waypoint 0 counts as reached at the *end* of each cycle (its
        return; the start at t = 0 is the initial condition); on an open path at t = 0.
        """
        arrivals = self._starts + self._durations  # end of segment i
        per_cycle = np.roll(arrivals, 1) if self.closed else np.concatenate(([0.0], arrivals))
        offsets = self.cycle_duration * np.arange(self.cycles)[:, None]
        return offsets + per_cycle[None, :]

    # Sampling ----------------------------------------------------------------------

    def sample(self, t: float) -> PathSample:
        """The reference at time ``t`` [s]; before 0 it rests at the start, after
        ``duration`` at the end (zero velocity and acceleration)."""
        if not math.isfinite(t):
            raise TaskDefinitionError(f"t: expected a finite time [s], got {t!r}")
        nseg, cycle_time = len(self._durations), self.cycle_duration
        if t >= self.duration:
            cycle, seg, u = self.cycles - 1, nseg - 1, 1.0
        else:
            tc = max(float(t), 0.0)
            cycle = min(int(tc // cycle_time), self.cycles - 1)
            local = tc - cycle * cycle_time
            seg = int(np.searchsorted(self._starts, local, side="right")) - 1
            seg = min(max(seg, 0), nseg - 1)
            u = (local - self._starts[seg]) / self._durations[seg]
        s, ds, dds = quintic(u)
        duration, delta = self._durations[seg], self._deltas[seg]
        at_rest = t < 0.0 or t >= self.duration
        return PathSample(
            t=float(t),
            position=self.waypoints[seg] + s * delta,
            velocity=np.zeros(3) if at_rest else (ds / duration) * delta,
            acceleration=np.zeros(3) if at_rest else (dds / duration**2) * delta,
            orientation=self.orientation,
            waypoint_index=(seg + 1) % len(self.waypoints),
            cycle=cycle,
        )

    def positions(self, times: np.ndarray) -> np.ndarray:
        """Reference positions at many times, shape (m, 3) [m] (e.g. ``tool_ref``)."""
        return np.array([self.sample(float(t)).position for t in np.asarray(times).ravel()])
