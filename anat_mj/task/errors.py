"""The task layer's domain exception."""

from __future__ import annotations

from anat_mj.errors import AnatError

__all__ = ["IkSolveError", "TaskDefinitionError"]


class TaskDefinitionError(AnatError, ValueError):
    """An invalid tool path, obstacle, IK setting or metric input; the message says
    what was received and what was expected."""


class IkSolveError(AnatError, RuntimeError):
    """The IK solver found no solution (an infeasible QP: e.g. frozen joints and
    limits that leave no admissible velocity)."""
