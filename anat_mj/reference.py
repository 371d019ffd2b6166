"""Joint-space reference trajectories.

Each reference is a frozen pydantic model with a ``type`` tag (the scenario's
``reference.type``), validated against the joint limits by :meth:`check_limits`
once the robot is known, and evaluated with :meth:`sample` into a preallocated
:class:`~anat_mj.stages.ReferenceSample`. Positions are in meters (q1 of the lift)
or radians, times in seconds, frequencies in Hz.

Joint values are given per joint name (``{q2: 0.3}``); joints left out hold their
initial position (offsets) or get zero (amplitudes).
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from anat_mj.stages import ReferenceSample

JointValues = dict[str, float]


class _Reference(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def joints(self) -> set[str]:
        """Joint names this reference mentions (checked against the robot)."""
        names: set[str] = set()
        for value in self.__dict__.values():
            if isinstance(value, dict):
                names |= set(value)
            elif isinstance(value, list):
                for item in value:
                    if isinstance(item, BaseModel):
                        names |= {
                            k for v in item.__dict__.values() if isinstance(v, dict) for k in v
                        }
        return names

    def bind(self, joint_names: tuple[str, ...], q0: np.ndarray) -> None:
        """Resolve joint names to arrays; ``q0`` (n,) is the initial position."""
        self._index = {name: i for i, name in enumerate(joint_names)}
        self._q0 = np.asarray(q0, float).copy()
        self._prepare()

    def _vector(self, values: JointValues, fill: np.ndarray | float) -> np.ndarray:
        out = np.array(np.broadcast_to(fill, self._q0.shape), dtype=float)
        for name, value in values.items():
            out[self._index[name]] = value
        return out

    def _prepare(self) -> None:
        raise NotImplementedError

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest position each joint's reference reaches (n,), (n,)."""
        raise NotImplementedError

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        """Write the reference at time ``t`` [s] into ``out`` and return it."""
        raise NotImplementedError


class Hold(_Reference):
    """Hold a position: ``q`` per joint, the initial position elsewhere."""

    type: Literal["hold"] = "hold"
    q: JointValues = Field(default_factory=dict)

    def _prepare(self) -> None:
        self._target = self._vector(self.q, self._q0)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self._target, self._target

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        out.q[:] = self._target
        out.qd[:] = 0.0
        out.qdd[:] = 0.0
        return out


class Step(_Reference):
    """Jump from the initial position to ``q`` at ``time`` [s]."""

    type: Literal["step"] = "step"
    q: JointValues
    time: float = Field(1.0, ge=0)

    def _prepare(self) -> None:
        self._target = self._vector(self.q, self._q0)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.minimum(self._q0, self._target), np.maximum(self._q0, self._target)

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        out.q[:] = self._target if t >= self.time else self._q0
        out.qd[:] = 0.0
        out.qdd[:] = 0.0
        return out


class SineComponent(BaseModel):
    """One sinusoid: amplitude [m or rad], frequency [Hz], phase [rad] per joint."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)
    amplitude: JointValues
    frequency: float = Field(gt=0)
    phase: JointValues = Field(default_factory=dict)


class MultiSine(_Reference):
    """offset + Σ_k A_k sin(2π f_k t + φ_k); the offset defaults to the initial position."""

    type: Literal["multisine"] = "multisine"
    components: list[SineComponent] = Field(min_length=1)
    offset: JointValues = Field(default_factory=dict)

    def _prepare(self) -> None:
        self._offset = self._vector(self.offset, self._q0)
        self._amp = np.stack([self._vector(c.amplitude, 0.0) for c in self.components])
        self._phase = np.stack([self._vector(c.phase, 0.0) for c in self.components])
        self._omega = np.array([2 * math.pi * c.frequency for c in self.components])[:, None]

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        reach = np.abs(self._amp).sum(axis=0)
        return self._offset - reach, self._offset + reach

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        arg = self._omega * t + self._phase
        s, c = np.sin(arg), np.cos(arg)
        out.q[:] = self._offset + (self._amp * s).sum(axis=0)
        out.qd[:] = (self._amp * self._omega * c).sum(axis=0)
        out.qdd[:] = -(self._amp * self._omega**2 * s).sum(axis=0)
        return out


class Sine(MultiSine):
    """One sinusoid per joint: offset + A sin(2π f t + φ)."""

    type: Literal["sine"] = "sine"  # type: ignore[assignment]
    components: list[SineComponent] = Field(default_factory=list)
    amplitude: JointValues = Field(default_factory=dict)
    frequency: float = Field(0.1, gt=0)
    phase: JointValues = Field(default_factory=dict)

    @model_validator(mode="after")
    def _one_component(self) -> Sine:
        if self.components:
            raise ValueError("a sine reference takes amplitude/frequency/phase, not components")
        comp = SineComponent(amplitude=self.amplitude, frequency=self.frequency, phase=self.phase)
        object.__setattr__(self, "components", [comp])
        return self


class Quintic(_Reference):
    """Smooth point-to-point motion from the initial position to ``q``, starting at
    ``start`` [s] and lasting ``duration`` [s], with zero velocity and acceleration at
    both ends (the quintic 10s³ − 15s⁴ + 6s⁵)."""

    type: Literal["quintic"] = "quintic"
    q: JointValues
    start: float = Field(0.0, ge=0)
    duration: float = Field(2.0, gt=0)

    def _prepare(self) -> None:
        self._target = self._vector(self.q, self._q0)
        self._delta = self._target - self._q0

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return np.minimum(self._q0, self._target), np.maximum(self._q0, self._target)

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        T = self.duration
        s = min(max((t - self.start) / T, 0.0), 1.0)
        shape = s**3 * (10 - 15 * s + 6 * s * s)
        dshape = 30 * s * s * (1 - s) ** 2 / T
        ddshape = 60 * s * (1 - s) * (1 - 2 * s) / (T * T)
        out.q[:] = self._q0 + self._delta * shape
        out.qd[:] = self._delta * dshape
        out.qdd[:] = self._delta * ddshape
        return out


Reference = Annotated[Hold | Step | Sine | MultiSine | Quintic, Field(discriminator="type")]


def check_limits(ref: _Reference, q_range: np.ndarray, joint_names: tuple[str, ...]) -> None:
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
