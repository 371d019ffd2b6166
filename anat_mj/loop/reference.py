"""Joint-space reference trajectories.

The scenario's ``reference`` block is a schema (:mod:`anat_mj.config.reference`). Once
the robot is known, :func:`bind_reference` turns it into a :class:`Trajectory` of plain arrays,
checked against the joint limits by :func:`check_limits` and evaluated every tick with
``sample`` into a preallocated :class:`~anat_mj.stages.ReferenceSample`. Positions
are in meters (q1 of the lift) or radians, times in seconds, frequencies in Hz.

Joint values are given per joint name (``{q2: 0.3}``); joints left out hold their
initial position (offsets) or get zero (amplitudes).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from anat_mj.config.reference import JointValues
from anat_mj.stages import ReferenceSample

if TYPE_CHECKING:
    from anat_mj.config.reference import Reference as ReferenceConfig

__all__ = [
    "SineStack",
    "Trajectory",
    "bind_reference",
    "check_limits",
    "sine_law",
    "stackable_sine",
]


class Trajectory:
    """A reference bound to a robot: plain arrays, evaluated every control tick.

    Attributes:
        low, high: (n,) the lowest and highest position each joint reaches.
    """

    low: np.ndarray
    high: np.ndarray

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.low, self.high

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        """Write the reference at time ``t`` [s] into ``out`` and return it."""
        raise NotImplementedError


class _Constant(Trajectory):
    def __init__(self, before: np.ndarray, after: np.ndarray, switch: float) -> None:
        self.before, self.after, self.switch = before, after, switch
        self.low, self.high = np.minimum(before, after), np.maximum(before, after)

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        out.q[:] = self.after if t >= self.switch else self.before
        out.qd[:] = 0.0
        out.qdd[:] = 0.0
        return out


class _Sines(Trajectory):
    def __init__(
        self, offset: np.ndarray, amp: np.ndarray, omega: np.ndarray, phase: np.ndarray
    ) -> None:
        self.offset, self.amp, self.omega, self.phase = offset, amp, omega, phase
        self.amp_omega = amp * omega
        self.amp_omega2 = -amp * omega**2
        self.arg, self.s = np.empty_like(amp), np.empty_like(amp)
        reach = np.abs(amp).sum(axis=0)
        self.low, self.high = offset - reach, offset + reach
        # One component (sine, the usual case): sine_law per joint in Python floats
        # (~10 small numpy calls cost more than a handful of joints). A joint with zero
        # amplitude is its offset with zero velocity and acceleration: offset + 0·sin =
        # offset exactly unless the offset is −0.0, which stays on the law.
        self._single = amp.shape[0] == 1
        if self._single:
            flat = (amp[0] == 0) & ~((offset == 0) & np.signbit(offset))
            self._const = [(j, float(offset[j])) for j in np.flatnonzero(flat)]
            # (j, offset, phase, A, A·ω, −A·ω²) of each joint, as _sample_one unpacks them
            rows = (offset, phase[0], amp[0], self.amp_omega[0], self.amp_omega2[0])
            self._joints = [(int(j), *(float(r[j]) for r in rows)) for j in np.flatnonzero(~flat)]
            self._omega0 = float(omega[0, 0])

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        if self._single:
            return self._sample_one(t, out)
        # In place: this runs every control tick.
        arg, s = self.arg, self.s
        np.multiply(self.omega, t, out=arg)
        arg += self.phase
        np.sin(arg, out=s)
        np.cos(arg, out=arg)
        out.q[:] = self.offset
        for k in range(s.shape[0]):  # one pass per sine component
            out.q += self.amp[k] * s[k]
        out.qd[:] = (self.amp_omega * arg).sum(axis=0)
        out.qdd[:] = (self.amp_omega2 * s).sum(axis=0)
        return out

    def _sample_one(self, t: float, out: ReferenceSample) -> ReferenceSample:
        q, qd, qdd = out.q, out.qd, out.qdd
        for j, off in self._const:
            q[j] = off
            qd[j] = 0.0
            qdd[j] = 0.0
        wt = self._omega0 * t
        for j, off, ph, a, ao, ao2 in self._joints:
            q[j], qd[j], qdd[j] = sine_law(wt, ph, off, a, ao, ao2)
        return out


def sine_law(
    wt: Any,
    phase: Any,
    offset: Any,
    amp: Any,
    amp_omega: Any,
    amp_omega2: Any,
    sin: Any = math.sin,
    cos: Any = math.cos,
) -> tuple[Any, Any, Any]:
    """One sine component's position, velocity and acceleration at ω·t = ``wt`` [rad].

    The one law of a one-component sine reference, for a joint in Python floats (``sin``
    and ``cos`` math's, the defaults) and for a (rows, n) world axis in arrays (``np.sin``,
    ``np.cos``): numpy's float64 sin and cos are libm's, which math's call, so both give
    the same floats. ``amp_omega`` is A·ω and ``amp_omega2`` −A·ω².
    """
    x = wt + phase
    s = sin(x)
    # 0.0 + ...: a sum over the components starts from 0 (so −0.0 → 0.0)
    return offset + amp * s, 0.0 + amp_omega * cos(x), 0.0 + amp_omega2 * s


class SineStack:
    """The one-component sine references of several worlds, sampled over a world axis.

    The same law as a single world's (:func:`sine_law`) over arrays, so the samples are
    bit-identical.

    Args:
        sines: One-component sine trajectories (:func:`stackable_sine`), one per row.
    """

    def __init__(self, sines: list[Trajectory]) -> None:
        one = [s for s in sines if isinstance(s, _Sines)]
        if len(one) != len(sines):
            raise TypeError("SineStack: expected one-component sine trajectories")
        self.offset = np.stack([s.offset for s in one])
        self.phase = np.stack([s.phase[0] for s in one])
        self.amp = np.stack([s.amp[0] for s in one])
        self.ao = np.stack([s.amp_omega[0] for s in one])
        self.ao2 = np.stack([s.amp_omega2[0] for s in one])
        self.omega0 = np.array([[float(s.omega[0, 0])] for s in one])
        if not np.isfinite(self.omega0).all() or not np.isfinite(self.phase).all():
            raise ValueError("SineStack: expected finite frequencies and phases")

    def sample(self, t: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        """The references at t [s] into the (rows, n) arrays q, qd and qdd."""
        # A flat joint needs no overwrite: with a zero amplitude the law gives its
        # offset (+0·sin, the offset not −0.0), 0.0 and 0.0 exactly.
        q[...], qd[...], qdd[...] = sine_law(
            self.omega0 * t, self.phase, self.offset, self.amp, self.ao, self.ao2, np.sin, np.cos
        )


def stackable_sine(trajectory: Trajectory) -> bool:
    """Whether a trajectory is a one-component sine (a row of a :class:`SineStack`)."""
    return isinstance(trajectory, _Sines) and trajectory.amp.shape[0] == 1


class _Quintic(Trajectory):
    def __init__(self, q0: np.ndarray, target: np.ndarray, start: float, duration: float):
        self.q0, self.delta, self.start, self.T = q0, target - q0, start, duration
        self.low, self.high = np.minimum(q0, target), np.maximum(q0, target)

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        T = self.T
        s = min(max((t - self.start) / T, 0.0), 1.0)
        np.multiply(self.delta, s**3 * (10 - 15 * s + 6 * s * s), out=out.q)
        out.q += self.q0
        np.multiply(self.delta, 30 * s * s * (1 - s) ** 2 / T, out=out.qd)
        np.multiply(self.delta, 60 * s * (1 - s) * (1 - 2 * s) / (T * T), out=out.qdd)
        return out


def bind_reference(
    reference: ReferenceConfig, joint_names: tuple[str, ...], q0: np.ndarray
) -> Trajectory:
    """The trajectory of a joint-space ``reference`` (the scenario's block) for a robot
    with these joints, starting at ``q0`` (n,).

    Raises:
        ValueError: For a ``tool_path``, which the IK solves in the loop instead.
    """
    index = {name: i for i, name in enumerate(joint_names)}
    q0 = np.asarray(q0, float).copy()

    def vector(values: JointValues, fill: np.ndarray | float) -> np.ndarray:
        out = np.array(np.broadcast_to(fill, q0.shape), dtype=float)
        for name, value in values.items():
            out[index[name]] = value
        return out

    r: Any = reference
    if r.type == "hold":
        target = vector(r.q, q0)
        return _Constant(target, target, 0.0)
    if r.type == "step":
        return _Constant(q0, vector(r.q, q0), r.time)
    if r.type in ("sine", "multisine"):
        amp = np.stack([vector(c.amplitude, 0.0) for c in r.components])
        phase = np.stack([vector(c.phase, 0.0) for c in r.components])
        omega = np.array([2 * math.pi * c.frequency for c in r.components])[:, None]
        return _Sines(vector(r.offset, q0), amp, omega, phase)
    if r.type == "quintic":
        return _Quintic(q0, vector(r.q, q0), r.start, r.duration)
    raise ValueError("a tool_path reference is solved by the IK (ik block), not bound")


def check_limits(ref: Trajectory, q_range: np.ndarray, joint_names: tuple[str, ...]) -> None:
    """Raise ValueError naming the joint if the reference leaves the joint limits."""
    low, high = ref.bounds()
    tol = 1e-9
    for i, name in enumerate(joint_names):
        lo_lim, hi_lim = q_range[i]
        if low[i] < lo_lim - tol or high[i] > hi_lim + tol:
            raise ValueError(
                f"joint {name} reference spans [{low[i]:.6g}, {high[i]:.6g}], outside the "
                f"joint limits [{lo_lim:.6g}, {hi_lim:.6g}]"
            )
