"""The ANAT arm as MJCF: modules, the assembler, parameters and kinematics."""

from anat_mj.model.assemble import Configuration, build, build_spec, to_xml
from anat_mj.model.kinematics import tool_jacobian, tool_pose
from anat_mj.model.parameters import ModelParameters

#: The checked-in models and the configuration each is generated from.
CHECKED_IN = {
    "anat7": Configuration(trunk=3, prismatic=True, wrist=True),
    "anat5": Configuration(trunk=4, prismatic=True, wrist=False),
    "anat3_planar": Configuration(trunk=3, prismatic=False, wrist=False),
}

__all__ = [
    "CHECKED_IN",
    "Configuration",
    "ModelParameters",
    "build",
    "build_spec",
    "to_xml",
    "tool_jacobian",
    "tool_pose",
]
