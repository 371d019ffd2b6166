"""Joint roles: each default class's joint, actuator and encoder parameters, written
onto an assembled robot (:func:`apply_parameters`, used by every assembler)."""

from __future__ import annotations

import mujoco

from anat_mj.model.parameters import ModelParameters, WheeledParameters

__all__ = ["RESOLUTION_PREFIX", "apply_parameters"]

#: Prefix of the custom numerics holding each encoder's resolution [m or rad].
RESOLUTION_PREFIX = "encoder_resolution_"


def _joint_roles(
    p: ModelParameters, arm_mass: float, wheel: WheeledParameters | None
) -> dict[str, tuple[float, float, float, float, float, float]]:
    """Per default class: armature, damping, frictionloss, force limit, encoder noise
    std and encoder resolution, in the joint's units."""
    rotary_encoder = (p.rotary_encoder_noise, p.rotary_encoder_resolution)
    roles = {
        "lift": (
            p.lift_armature,
            p.lift_damping,
            p.lift_frictionloss,
            p.lift_force(arm_mass),
            p.lift_encoder_noise,
            p.lift_encoder_resolution,
        ),
        "rotary": (
            p.rotary_armature,
            p.rotary_damping,
            p.rotary_frictionloss,
            p.rotary_torque_limit,
            *rotary_encoder,
        ),
        "wrist": (
            p.wrist_armature,
            p.wrist_damping,
            p.wrist_frictionloss,
            p.wrist_torque_limit,
            *rotary_encoder,
        ),
    }
    if wheel is not None:
        roles["wheel"] = (
            wheel.armature,
            wheel.damping,
            wheel.frictionloss,
            wheel.torque_limit,
            wheel.encoder_noise,
            wheel.encoder_resolution,
        )
    return roles


def apply_parameters(
    spec: mujoco.MjSpec,
    p: ModelParameters,
    arm_mass: float,
    wheel: WheeledParameters | None = None,
) -> None:
    """Write the joint, actuator and encoder parameters onto every actuated joint and
    onto the default classes (so the written MJCF stays compact).

    Args:
        spec: The assembled robot; a free joint (a mobile base) is left alone.
        p: The arm modules' parameters.
        arm_mass: Mass the lift carries [kg], which sizes its force limit.
        wheel: The wheeled modules' parameters; None on a robot without wheels.
    """
    roles = _joint_roles(p, arm_mass, wheel)

    def put(joint: mujoco.MjsJoint, actuator: mujoco.MjsActuator, cls: str) -> None:
        armature, damping, frictionloss, limit = roles[cls][:4]
        joint.armature = armature
        joint.damping = [damping, 0.0, 0.0]
        joint.frictionloss = frictionloss
        actuator.ctrlrange = [-limit, limit]
        actuator.forcerange = [-limit, limit]

    for cls in roles:
        default = spec.find_default(cls)
        put(default.joint, default.actuator, cls)
    for joint in spec.joints:
        if joint.type == mujoco.mjtJoint.mjJNT_FREE:
            continue
        cls = joint.classname.name
        put(joint, spec.actuator(joint.name), cls)
        spec.sensor(joint.name).noise, resolution = roles[cls][4:]
        spec.add_numeric(name=f"{RESOLUTION_PREFIX}{joint.name}", data=[resolution])
