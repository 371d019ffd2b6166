"""The task layer's domain exception, and the checks of numbers and vectors that raise it."""

from __future__ import annotations

import math

import numpy as np

from anat_mj.errors import AnatError, quote

__all__ = ["IkSolveError", "TaskDefinitionError", "check_number", "check_vector"]


class TaskDefinitionError(AnatError, ValueError):
    """An invalid tool path, obstacle, IK setting or metric input; the message says
    what was received and what was expected."""


class IkSolveError(AnatError, RuntimeError):
    """The IK solver found no solution (an infeasible QP: e.g. frozen joints and
    limits that leave no admissible velocity)."""


def check_number(value: object, what: str, *, strict: bool = True, unit: str = "") -> float:
    """``value`` as a float: a finite number > 0 (``strict``) or >= 0, else
    TaskDefinitionError naming ``what``; ``unit`` (``" [m]"``) is shown in the messages."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
        raise TaskDefinitionError(f"{what}: expected a number{unit}, got {quote(value)}")
    if not (math.isfinite(value) and (value > 0.0 if strict else value >= 0.0)):
        bound = ">" if strict else ">="
        raise TaskDefinitionError(f"{what}: expected a finite value {bound} 0{unit}, got {value}")
    return float(value)


def check_vector(value: object, size: int, what: str) -> np.ndarray:
    """``value`` as a new float array of shape (size,) with finite entries, else
    TaskDefinitionError naming ``what``."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TaskDefinitionError(f"{what}: expected {size} numbers, got {quote(value)}") from exc
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise TaskDefinitionError(f"{what}: expected {size} finite numbers, got {quote(value)}")
    return array
