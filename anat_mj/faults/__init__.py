"""Fault injection: definitions, time profiles, sensor/actuator/component faults and
the owner of MuJoCo's callbacks. See docs/faults.md."""

from anat_mj.faults.profiles import TIME_TOL, Profile
from anat_mj.faults.spec import (
    MENU,
    PROFILE_PARAMS,
    FaultModelError,
    FaultSpec,
    fault_error,
    resolved_id,
)
from anat_mj.plant.callbacks import installed, live_owner, owned_callbacks

__all__ = [
    "MENU",
    "PROFILE_PARAMS",
    "TIME_TOL",
    "FaultModelError",
    "FaultSpec",
    "Profile",
    "fault_error",
    "installed",
    "live_owner",
    "owned_callbacks",
    "resolved_id",
]
