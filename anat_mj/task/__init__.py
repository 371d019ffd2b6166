"""Cartesian tasks for the tool site (issue 13): tool paths, obstacles, differential
IK (``anat_mj.task.ik``) and task metrics (ISO 9283 pose accuracy and repeatability)."""

from __future__ import annotations

from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.obstacles import Box, Obstacle, Sphere
from anat_mj.task.path import PathSample, ToolPath

__all__ = ["Box", "Obstacle", "PathSample", "Sphere", "TaskDefinitionError", "ToolPath"]
