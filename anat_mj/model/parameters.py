"""Physical parameters of the ANAT modules.

The thesis (chapter 1 and the appendix) fixes the module length, mass and Izz;
every other value is a documented choice. Each field's source and reasoning is
in ``models/README.md``; the module MJCF files carry the same defaults, and a
test keeps the two equal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from anat_mj.errors import ModelParameterError

__all__ = ["ModelParameters", "WheeledParameters"]

#: Thesis appendix, "Kinematic parameters": module length [m].
THESIS_LINK_LENGTH = 0.1228
#: Thesis appendix, "Estimated dynamics parameters": module mass [kg].
THESIS_MODULE_MASS = 3.0
#: Thesis appendix: module inertia about its joint-parallel axis [kg·m²].
THESIS_MODULE_IZZ = 0.0038
#: Thesis table 1.2: prismatic stroke [m].
THESIS_LIFT_STROKE = (0.57, 1.27)
#: Thesis table 1.2: rotary joint range [rad].
THESIS_ROTARY_RANGE = (-math.pi / 2, math.pi / 2)
#: Maximum number of trunk modules ANAT claims (32 DOF).
MAX_TRUNK_MODULES = 32


@dataclass(frozen=True)
class ModelParameters:
    """Parameters of an assembled ANAT arm. Lengths in meters, masses in kg,
    inertias in kg·m², damping in N·s/m or N·m·s/rad, forces in N or N·m.

    ``l1 + l2 + l3 + l4`` must equal ``link_length`` (the relation printed
    under DH table 1.3).
    """

    link_length: float = THESIS_LINK_LENGTH
    l1: float = 0.06  # lift carriage arm: DH a1
    l2: float = 0.025  # wrist joint a height: DH d5
    l3: float = 0.02  # wrist a to b: DH a5
    l4: float = 0.0178  # wrist b to tool frame: DH d7 = -L4
    l5: float = 0.03  # tool flange centre of mass beyond frame 7 (table 1.4)
    module_mass: float = THESIS_MODULE_MASS
    module_izz: float = THESIS_MODULE_IZZ
    module_ixx: float = THESIS_MODULE_IZZ  # not in the thesis; never enters the trunk dynamics
    lift_mass: float = THESIS_MODULE_MASS
    wrist_masses: tuple[float, float, float] = (1.0, 0.5, 0.3)
    wrist_inertias: tuple[float, float, float] = (5e-4, 2e-4, 1e-4)
    lift_armature: float = 0.5
    lift_damping: float = 20.0
    lift_frictionloss: float = 2.0
    rotary_armature: float = 0.005
    rotary_damping: float = 0.1
    rotary_frictionloss: float = 0.02
    wrist_armature: float = 0.002
    wrist_damping: float = 0.05
    wrist_frictionloss: float = 0.01
    lift_force_limit: float | None = None  # None: sized to the arm's weight, see lift_force()
    rotary_torque_limit: float = 20.0
    wrist_torque_limit: float = 5.0
    lift_encoder_noise: float = 1e-5  # [m], std
    rotary_encoder_noise: float = 1e-4  # [rad], std
    lift_encoder_resolution: float = 1e-6  # [m]
    rotary_encoder_resolution: float = 2 * math.pi / 2**17  # [rad], a 17-bit encoder
    pedestal_height: float = 0.57  # [m], mount height of a trunk without the lift

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            for v in values:
                if v is None:
                    continue
                if not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                    raise ModelParameterError(
                        f"ModelParameters.{f.name}: expected a finite number >= 0, got {value!r}"
                    )
        positive = ("link_length", "module_mass", "module_izz", "module_ixx", "lift_mass")
        for name in positive:
            if getattr(self, name) <= 0:
                raise ModelParameterError(
                    f"ModelParameters.{name}: expected > 0, got {getattr(self, name)!r}"
                )
        total = self.l1 + self.l2 + self.l3 + self.l4
        if abs(total - self.link_length) > 1e-9:
            raise ModelParameterError(
                "ModelParameters: l1 + l2 + l3 + l4 must equal link_length "
                f"(thesis, under table 1.3); got {total!r} against {self.link_length!r}"
            )

    def lift_force(self, total_mass: float) -> float:
        """Lift force limit [N]: the set value, or 1.5x the arm's weight rounded up
        to 50 N, and never below 500 N."""
        if self.lift_force_limit is not None:
            return self.lift_force_limit
        return max(500.0, 50.0 * math.ceil(1.5 * total_mass * 9.81 / 50.0))


@dataclass(frozen=True)
class WheeledParameters:
    """Parameters of the wheeled module (patent type 300). Lengths in meters, masses
    in kg, inertias in kg·m², torques in N·m, damping in N·m·s/rad.

    The thesis gives none of them: each is a documented choice (models/README.md).
    The wheel motor is the rotary module's geared motor, so its armature, damping,
    friction, torque limit and encoder default to the rotary module's values.
    """

    module_length: float = 3 * THESIS_LINK_LENGTH  # chassis, mount to tip (x)
    chassis_width: float = 0.3  # along the axle (y)
    chassis_height: float = 0.08
    chassis_mass: float = 8.0
    track: float = 0.4  # wheel centre to wheel centre, along the axle
    wheel_radius: float = 0.075
    wheel_width: float = 0.04
    wheel_mass: float = 1.0
    tyre_friction: float = 0.8  # sliding, tyre on floor (the tyre's priority sets it)
    armature: float = 0.005
    damping: float = 0.1
    frictionloss: float = 0.02
    torque_limit: float = 20.0
    encoder_noise: float = 1e-4  # [rad], std
    encoder_resolution: float = 2 * math.pi / 2**17  # [rad], a 17-bit encoder
    column_mass: float = 3.0  # the lift's column, carried by a mobile base
    imu_gyro_noise: float = 1e-3  # [rad/s], std
    imu_accel_noise: float = 1e-2  # [m/s²], std

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ModelParameterError(
                    f"WheeledParameters.{f.name}: expected a finite number, got {v!r}"
                )
            zero_ok = f.name in {"armature", "damping", "frictionloss"} or "noise" in f.name
            if v < 0 or (v == 0 and not zero_ok):
                raise ModelParameterError(f"WheeledParameters.{f.name}: expected > 0, got {v!r}")
        if self.track - self.wheel_width <= self.chassis_width:
            raise ModelParameterError(
                "WheeledParameters: the wheels must clear the chassis: expected track - "
                f"wheel_width > chassis_width, got {self.track!r} - {self.wheel_width!r} "
                f"<= {self.chassis_width!r}"
            )
        if self.chassis_height / 2 >= self.wheel_radius:
            raise ModelParameterError(
                "WheeledParameters: the chassis must clear the floor: expected "
                f"chassis_height / 2 < wheel_radius, got {self.chassis_height!r} / 2 >= "
                f"{self.wheel_radius!r}"
            )

    def chassis_inertia(self) -> tuple[float, float, float]:
        """Principal inertias of the chassis, a solid box [kg·m²]."""
        a, b, c = self.module_length, self.chassis_width, self.chassis_height
        k = self.chassis_mass / 12.0
        return (k * (b * b + c * c), k * (a * a + c * c), k * (a * a + b * b))

    def wheel_inertia(self) -> tuple[float, float, float]:
        """Principal inertias of a wheel, a solid cylinder about the y axle [kg·m²]."""
        r, w, m = self.wheel_radius, self.wheel_width, self.wheel_mass
        radial = m * (3 * r * r + w * w) / 12.0
        return (radial, m * r * r / 2.0, radial)
