"""The scenario's ``reference`` block: joint-space references and the ``tool_path``.

Each reference is a frozen pydantic model with a ``type`` tag (the scenario's
``reference.type``). This is the schema only: once the robot is known,
:func:`anat_mj.loop.reference.bind_reference` turns a joint-space reference into the trajectory
the loop samples, and a ``tool_path`` is solved by the IK in the loop
(:mod:`anat_mj.loop.task_reference`). Positions are in meters (q1 of the lift) or
radians, times in seconds, frequencies in Hz.

Joint values are given per joint name (``{q2: 0.3}``); joints left out hold their
initial position (offsets) or get zero (amplitudes).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "Hold",
    "JointValues",
    "MultiSine",
    "Quintic",
    "Reference",
    "Sine",
    "SineComponent",
    "Step",
    "ToolPathReference",
]

JointValues = dict[str, float]


class _Reference(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    def joints(self) -> set[str]:
        """Joint names this reference mentions (checked against the robot)."""
        items = [self] + [
            item
            for value in self.__dict__.values()
            if isinstance(value, list)
            for item in value
            if isinstance(item, BaseModel)
        ]
        return {
            k for item in items for v in item.__dict__.values() if isinstance(v, dict) for k in v
        }


class Hold(_Reference):
    """Hold a position: ``q`` per joint, the initial position elsewhere."""

    type: Literal["hold"] = "hold"
    q: JointValues = Field(default_factory=dict)


class Step(_Reference):
    """Jump from the initial position to ``q`` at ``time`` [s]."""

    type: Literal["step"] = "step"
    q: JointValues
    time: float = Field(1.0, ge=0)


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


class ToolPathReference(_Reference):
    """A task-space reference: the ``tool`` site through ``waypoints`` (world frame,
    [m]) at mean speed ``speed`` [m/s], ``cycles`` times (a closed polygon), holding
    ``orientation`` (unit quaternion w, x, y, z) when given. It holds the initial pose
    until ``start`` [s]. The scenario's ``ik`` block solves it into joint references
    inside the loop (:mod:`anat_mj.loop.task_reference`); it is never bound."""

    type: Literal["tool_path"] = "tool_path"
    waypoints: list[Annotated[list[float], Field(min_length=3, max_length=3)]] = Field(min_length=2)
    speed: float = Field(gt=0)
    cycles: int = Field(1, ge=1)
    orientation: Annotated[list[float], Field(min_length=4, max_length=4)] | None = None
    closed: bool = True
    start: float = Field(0.0, ge=0)

    def joints(self) -> set[str]:
        return set()


Reference = Annotated[
    Hold | Step | Sine | MultiSine | Quintic | ToolPathReference, Field(discriminator="type")
]
