"""What a fault is: the validated, frozen definition the scenario hands the plant.

Checks that need only the definition itself (a type from the target's menu, a
magnitude in its range, the profile's parameters) are pydantic validators, so a
scenario error names the field (``faults[2].rate``). Checks that need the model (the
joint exists, a saturation limit below the actuator's own, garbage needs a limited
joint) are done by the plant, which raises :func:`fault_error`.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError, ValidationError

from anat_mj.errors import FaultDefinitionError
from anat_mj.faults.triggers import Trigger

__all__ = ["FaultModelError", "FaultSpec", "fault_error", "resolved_id"]

Target = Literal["sensor", "actuator", "component"]
ProfileName = Literal["abrupt", "incipient", "ramp", "intermittent"]

#: The fault menu: target -> type -> magnitude range (lo, hi), None where unused.
MENU: dict[str, dict[str, tuple[float, float] | None]] = {
    "sensor": {
        "bias": (-math.inf, math.inf),
        "scale": (-1.0, math.inf),
        "stuck": None,
        "constant": (-math.inf, math.inf),
        "noise": (0.0, math.inf),
        "delay": (0.0, math.inf),
        "garbage": None,
    },
    "actuator": {
        "loss_of_effectiveness": (0.0, 1.0),
        "bias": (-math.inf, math.inf),
        "stuck": None,
        "float": None,
        "saturation": (0.0, math.inf),
    },
    "component": {
        "payload": (0.0, math.inf),
        "friction": (0.0, math.inf),
        "frictionloss": (0.0, math.inf),
        "locked": None,
    },
}

#: The parameters each profile takes (every other profile parameter must be unset).
PROFILE_PARAMS: dict[str, tuple[str, ...]] = {
    "abrupt": (),
    "incipient": ("rate",),
    "ramp": ("ramp_time",),
    "intermittent": ("period", "duty"),
}


class FaultSpec(BaseModel):
    """One injected fault.

    Attributes:
        id: Name used in recordings and metrics; default ``<target>_<type>_<joint>``
            (``..._tool`` for a payload), see :func:`resolved_id`.
        target: ``sensor`` | ``actuator`` | ``component``.
        joint: The joint (``q3``) whose encoder, actuator or mechanics fail. Required
            except for ``payload``, which sits at the ``tool`` site and ignores it.
        type: A type from the target's menu (:data:`MENU`).
        magnitude: Size m of the fault, in the type's units (see docs/faults.md).
        onset: Fault time T_f [s], >= 0; or None with a ``start`` trigger.
        start: What starts the fault instead of a time (:mod:`anat_mj.faults.triggers`:
            a condition on a recorded signal, or an event); exactly one of onset and
            start is given.
        end: Optional end [s], > onset; the fault is absent from ``end`` on.
        stop: Optional trigger that ends the fault instead of a time (not with ``end``);
            it is checked from the fault's onset on.
        profile: Time profile β(t) ∈ [0, 1] that scales the effect.
        rate: Incipient evolution rate φ [1/s], > 0 (eq. 4.7).
        ramp_time: Ramp duration [s], > 0.
        period: Intermittent period [s], > 0.
        duty: Intermittent on-fraction, in (0, 1].
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    id: str | None = None
    target: Target
    joint: str | None = None
    type: str
    magnitude: float = Field(0.0, allow_inf_nan=False)
    onset: float | None = Field(None, ge=0.0, allow_inf_nan=False)
    start: Trigger | None = None
    end: float | None = Field(None, allow_inf_nan=False)
    stop: Trigger | None = None
    profile: ProfileName = "abrupt"
    rate: float | None = Field(None, allow_inf_nan=False)
    ramp_time: float | None = Field(None, allow_inf_nan=False)
    period: float | None = Field(None, allow_inf_nan=False)
    duty: float | None = Field(None, allow_inf_nan=False)

    @model_validator(mode="after")
    def _check(self) -> FaultSpec:
        errors = _cross_field_errors(self)
        if errors:
            raise ValidationError.from_exception_data(
                "FaultSpec",
                [
                    InitErrorDetails(
                        type=PydanticCustomError("fault_definition", msg),
                        loc=(field,),
                        input=getattr(self, field),
                    )
                    for field, msg in errors
                ],
            )
        return self


def _cross_field_errors(f: FaultSpec) -> list[tuple[str, str]]:
    """(field, message) for every check that involves more than one field."""
    menu = MENU[f.target]
    if f.type not in menu:
        return [("type", f"expected one of {sorted(menu)} for target '{f.target}'")]
    out: list[tuple[str, str]] = []
    if f.joint is None and f.type != "payload":
        out.append(("joint", f"required for {f.target} fault '{f.type}' (e.g. 'q3')"))
    limits = menu[f.type]
    if limits is not None and not limits[0] <= f.magnitude <= limits[1]:
        out.append(("magnitude", f"expected in [{limits[0]}, {limits[1]}] for '{f.type}'"))
    if f.onset is None and f.start is None:
        out.append(("onset", "required: a time [s], or a 'start' trigger instead"))
    elif f.onset is not None and f.start is not None:
        out.append(("start", f"expected either onset or start, not both (onset = {f.onset} s)"))
    if f.end is not None and f.stop is not None:
        out.append(("stop", f"expected either end or stop, not both (end = {f.end} s)"))
    if f.end is not None and f.onset is not None and not f.end > f.onset:
        out.append(("end", f"expected > onset = {f.onset} s"))
    wanted = PROFILE_PARAMS[f.profile]
    for name in ("rate", "ramp_time", "period", "duty"):
        value = getattr(f, name)
        if name in wanted and value is None:
            out.append((name, f"required by profile '{f.profile}'"))
        elif name not in wanted and value is not None:
            user = next(p for p, names in PROFILE_PARAMS.items() if name in names)
            out.append((name, f"only used by profile '{user}', not '{f.profile}'"))
        elif name == "duty" and value is not None and not 0.0 < value <= 1.0:
            out.append((name, "expected in (0, 1]"))
        elif name != "duty" and value is not None and not value > 0.0:
            out.append((name, f"expected > 0 {'1/s' if name == 'rate' else 's'}"))
    return out


def resolved_id(spec: FaultSpec) -> str:
    """The fault's id: its own, or ``<target>_<type>_<joint>`` (``tool`` for a payload)."""
    if spec.id is not None:
        return spec.id
    return f"{spec.target}_{spec.type}_{spec.joint or 'tool'}"


class FaultModelError(FaultDefinitionError):
    """A fault that cannot be applied to this model.

    Attributes:
        fault_id: The fault's (resolved) id.
        field: The FaultSpec field at fault.
    """

    def __init__(self, fault_id: str, field: str, message: str) -> None:
        super().__init__(f"fault '{fault_id}' field '{field}': {message}")
        self.fault_id = fault_id
        self.field = field


def fault_error(spec: FaultSpec | str, field: str, message: str) -> FaultModelError:
    """Build the error for a model-dependent check: message ``fault '<id>' field '<field>': ...``.

    Args:
        spec: The fault (or its id).
        field: The field that is wrong (``joint``, ``magnitude``...).
        message: What was received and what was expected.
    """
    fault_id = spec if isinstance(spec, str) else resolved_id(spec)
    return FaultModelError(fault_id, field, message)
