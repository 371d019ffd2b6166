"""Differential inverse kinematics of the tool site: an interface and two solvers.

``PinvSolver`` (damped least squares with a null-space term, numpy only) and
``MinkSolver`` (mink's QP formulation, solver daqp; imported lazily so that numpy-only
users do not need mink).
"""

from __future__ import annotations

from typing import Any

from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.ik.pinv import PinvSolver
from anat_mj.task.ik.solver import IkSolver, IkStep, default_posture

__all__ = ["IkSolver", "IkStep", "MinkSolver", "PinvSolver", "default_posture", "make_solver"]


def __getattr__(name: str) -> Any:
    if name == "MinkSolver":
        from anat_mj.task.ik.mink_solver import MinkSolver

        return MinkSolver
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_solver(name: str, model: Any, **options: Any) -> IkSolver:
    """The solver registered as ``name`` (``ik.solver``: ``pinv`` or ``mink``)."""
    if name == "pinv":
        return PinvSolver(model, **options)
    if name == "mink":
        return __getattr__("MinkSolver")(model, **options)
    raise TaskDefinitionError(f"ik.solver: expected 'pinv' or 'mink', got {name!r}")
