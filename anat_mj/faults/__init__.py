"""Fault injection: definitions, time profiles, sensor/actuator/component faults. The
owner of MuJoCo's callbacks that applies them is :mod:`anat_mj.plant.callbacks`. See
docs/faults.md."""

from anat_mj.faults.profiles import TIME_TOL, Profile
from anat_mj.faults.spec import (
    MENU,
    PROFILE_PARAMS,
    FaultModelError,
    FaultSpec,
    fault_error,
    resolved_id,
)

__all__ = [
    "MENU",
    "PROFILE_PARAMS",
    "TIME_TOL",
    "FaultModelError",
    "FaultSpec",
    "Profile",
    "fault_error",
    "resolved_id",
]
