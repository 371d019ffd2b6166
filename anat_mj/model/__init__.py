"""The ANAT robots as MJCF: modules, the assembler, parameters and kinematics."""

from anat_mj.model.assemble import Configuration, build, build_spec, to_xml
from anat_mj.model.chain import ModuleChain, ModuleChainError
from anat_mj.model.kinematics import tool_jacobian, tool_pose
from anat_mj.model.parameters import ModelParameters, WheeledParameters
from anat_mj.model.robot import build_robot, robot_spec, robot_xml

#: The checked-in models and the configuration each is generated from.
CHECKED_IN = {
    "anat7": Configuration(trunk=3, prismatic=True, wrist=True),
    "anat5": Configuration(trunk=4, prismatic=True, wrist=False),
    "anat3_planar": Configuration(trunk=3, prismatic=False, wrist=False),
}

#: The checked-in mobile robots (wheeled modules) and the module list of each.
CHECKED_IN_MOBILE = {
    # a skid-steer base of two wheeled modules carrying the anat5 arm
    "anat_mobile5": ModuleChain.parse(["wheeled*2", "prismatic", "rotary*4"]),
    # a wheeled snake: three axles joined by two rotary (yaw) modules
    "anat_snake": ModuleChain.parse(["wheeled", "rotary", "wheeled", "rotary", "wheeled"]),
}

__all__ = [
    "CHECKED_IN",
    "CHECKED_IN_MOBILE",
    "Configuration",
    "ModelParameters",
    "ModuleChain",
    "ModuleChainError",
    "WheeledParameters",
    "build",
    "build_robot",
    "build_spec",
    "robot_spec",
    "robot_xml",
    "to_xml",
    "tool_jacobian",
    "tool_pose",
]
