"""What may start or stop a fault besides a time: a condition on a recorded signal, or
an event (another fault's onset, an isolation, a brake, the tool near an obstacle).

A trigger is structured YAML, validated here like every other key and never evaluated
as code. Its meaning over time (when it fires, and the onset that follows) is
:mod:`anat_mj.loop.triggers`'s, and docs/faults.md's "Triggers" section.

Examples, as a fault's ``start`` (or ``stop``)::

    start: {signal: q.q3, above: 0.5, for: 0.05}        # q3 > 0.5 rad, held 50 ms
    start: {signal: tau_cmd.q2, above: 40, abs: true}   # |tau_cmd.q2| > 40 N*m
    start: {event: onset, fault: motor_q3, delay: 0.2}  # 0.2 s after motor_q3's onset
    start: {event: isolation, target: actuator, joint: q3}
    start: {event: brake, joint: q4}
    start: {event: obstacle, within: 0.05}              # tool within 5 cm of an obstacle
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag, model_validator

__all__ = [
    "TRIGGER_TAGS",
    "BrakeEvent",
    "Condition",
    "IsolationEvent",
    "ObstacleEvent",
    "OnsetEvent",
    "Trigger",
    "describe",
    "referenced_faults",
]

_STRICT = ConfigDict(frozen=True, extra="forbid", populate_by_name=True)


class _Delayed(BaseModel):
    """Shared by every trigger: the fault starts (or stops) this long after it fires."""

    model_config = _STRICT

    delay: float = Field(0.0, ge=0.0, allow_inf_nan=False)
    """[s] after the trigger fires, >= 0."""


class Condition(_Delayed):
    """``signal`` compared with a threshold, held for ``for`` seconds.

    Attributes:
        signal: A column the recorder writes at each tick: ``q.<joint>``,
            ``qd.<joint>``, ``y.<joint>``, ``qref.<joint>``, ``qhat.<joint>``,
            ``tau_cmd.<joint>``, ``fhat.<joint>``, ``residual.<r>``, ``threshold.<r>``,
            ``alarm.<r>``, ``fault.<id>``, ``tool.x|y|z`` (tool_path runs), or ``t``.
        above: The condition is ``value > above`` (exactly one of above and below).
        below: The condition is ``value < below``.
        hold: ``for`` in YAML: how long it must have held [s], >= 0 (0: one tick).
        abs: Compare ``|value|`` (a torque beyond 80 % of its limit either way).
    """

    signal: str = Field(min_length=1)
    above: float | None = Field(None, allow_inf_nan=False)
    below: float | None = Field(None, allow_inf_nan=False)
    hold: float = Field(0.0, alias="for", ge=0.0, allow_inf_nan=False)
    abs: bool = False

    @model_validator(mode="after")
    def _one_comparison(self) -> Condition:
        if (self.above is None) == (self.below is None):
            raise ValueError("expected exactly one of 'above' and 'below' (the comparison)")
        return self


class OnsetEvent(_Delayed):
    """Another fault's onset: a cascade (a failing motor that overloads its neighbour).

    Attributes:
        fault: The other fault's id (its ``id``, or the resolved ``f<i>_...`` one).
    """

    event: Literal["onset"]
    fault: str = Field(min_length=1)


class IsolationEvent(_Delayed):
    """The supervisor's isolation of a fault, optionally only of this target and joint."""

    event: Literal["isolation"]
    target: Literal["sensor", "actuator"] | None = None
    joint: str | None = None


class BrakeEvent(_Delayed):
    """A brake the supervisor engages (tool_path runs), optionally only on this joint."""

    event: Literal["brake"]
    joint: str | None = None


class ObstacleEvent(_Delayed):
    """The tool site within ``within`` metres of an obstacle's surface.

    Attributes:
        within: The distance [m], >= 0 (0: touching or inside).
        obstacle: An obstacle's name (``scene.obstacles[i].name``); None: any of them.
    """

    event: Literal["obstacle"]
    within: float = Field(ge=0.0, allow_inf_nan=False)
    obstacle: str | None = None


def _tag(value: Any) -> str | None:
    """The member a mapping is: a ``signal`` key makes a condition, else its ``event``."""
    if isinstance(value, BaseModel):
        value = value.model_dump(by_alias=True)
    if not isinstance(value, dict):
        return None
    if "signal" in value:
        return "trigger:condition"
    return f"trigger:{value.get('event')}"


#: The tags the union adds to an error's location (the scenario drops them).
TRIGGER_TAGS = frozenset(
    f"trigger:{name}" for name in ("condition", "onset", "isolation", "brake", "obstacle")
)

#: A fault's ``start`` or ``stop``.
Trigger = Annotated[
    Annotated[Condition, Tag("trigger:condition")]
    | Annotated[OnsetEvent, Tag("trigger:onset")]
    | Annotated[IsolationEvent, Tag("trigger:isolation")]
    | Annotated[BrakeEvent, Tag("trigger:brake")]
    | Annotated[ObstacleEvent, Tag("trigger:obstacle")],
    Discriminator(
        _tag,
        custom_error_type="trigger",
        custom_error_message=(
            "expected a condition {signal, above|below, for, abs} or an event "
            "{event: onset|isolation|brake|obstacle, ...}"
        ),
    ),
]


def referenced_faults(trigger: Any) -> set[str]:
    """The fault ids a trigger waits on: an onset event's fault, a ``fault.<id>`` signal."""
    if isinstance(trigger, OnsetEvent):
        return {trigger.fault}
    if isinstance(trigger, Condition) and trigger.signal.startswith("fault."):
        return {trigger.signal.removeprefix("fault.")}
    return set()


def describe(trigger: Any) -> str:
    """One line for logs: ``q.q3 > 0.5 for 0.05 s``, ``0.2 s after motor_q3's onset``."""
    delay = f", then {trigger.delay:g} s" if trigger.delay else ""
    if isinstance(trigger, Condition):
        value = f"|{trigger.signal}|" if trigger.abs else trigger.signal
        op, limit = (">", trigger.above) if trigger.above is not None else ("<", trigger.below)
        held = f" for {trigger.hold:g} s" if trigger.hold else ""
        return f"{value} {op} {limit:g}{held}{delay}"
    if isinstance(trigger, OnsetEvent):
        return f"{trigger.delay:g} s after {trigger.fault}'s onset"
    if isinstance(trigger, IsolationEvent):
        what = " ".join(x for x in (trigger.target, trigger.joint) if x) or "any fault"
        return f"isolation of {what}{delay}"
    if isinstance(trigger, BrakeEvent):
        return f"brake on {trigger.joint or 'any joint'}{delay}"
    name = trigger.obstacle or "an obstacle"
    return f"tool within {trigger.within:g} m of {name}{delay}"
