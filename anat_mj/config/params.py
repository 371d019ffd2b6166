"""The checks every stage's tuning parameters share, and their one domain exception.

Stages validate their keyword arguments in ``__init__`` (mink's style: validate in the
constructor and show what was received). Each check names the parameter as a key path,
``<owner>.<key>`` (``stw_tosmo.substeps``), which the scenario loader prefixes with the
file and the stage's key (``fdi.observer``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from anat_mj.errors import ScenarioError

__all__ = [
    "GainLike",
    "ParameterError",
    "broadcast_gain",
    "check_choice",
    "check_gain",
    "nonnegative",
    "per_joint",
    "positive",
    "refuse_booleans",
]

#: A gain as a scenario gives it: a number, or one number per joint.
GainLike = float | Sequence[float]


class ParameterError(ScenarioError):
    """A stage's tuning parameter is of the wrong kind, shape or range."""


def refuse_booleans(label: str, value: object) -> None:
    """Raise ParameterError if ``value`` is a boolean or a sequence holding one.

    numpy (and float()) read ``true`` as 1.0, so ``kp: [true, 5.8]`` would otherwise
    pass as a gain of 1.

    Args:
        label: The key path for the message (``pd.kp``).
        value: The parameter as given in the scenario.
    """
    items = value if isinstance(value, list | tuple) else [value]
    if any(isinstance(v, bool) for v in items):
        raise ParameterError(f"{label}: expected numbers, not booleans, got {value!r}")


def check_choice(owner: str, key: str, value: object, allowed: Sequence[str]) -> str:
    """An enumerated option, one of ``allowed``."""
    if value not in allowed:
        raise ParameterError(f"{owner}.{key}: expected one of {list(allowed)}, got {value!r}")
    return str(value)


def positive(owner: str, key: str, value: object, *, integer: bool = False) -> float:
    """A finite scalar > 0 (or, with ``integer``, a positive whole number)."""
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if ok and integer:
        ok = float(value).is_integer()  # type: ignore[arg-type]
    if not ok or not np.isfinite(value) or value <= 0:  # type: ignore[operator]
        kind = "a positive integer" if integer else "a finite number > 0"
        raise ParameterError(f"{owner}.{key}: expected {kind}, got {value!r}")
    return float(value)  # type: ignore[arg-type]


def nonnegative(owner: str, key: str, value: object, unit: str = "") -> float:
    """A finite scalar >= 0; ``unit`` (``"s"``) is shown in the message."""
    shown = f" [{unit}]" if unit else ""
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise ParameterError(f"{owner}.{key}: expected a number >= 0{shown}, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"{owner}.{key}: expected a finite number, got {value!r}")
    return float(value)


def per_joint(owner: str, key: str, value: object, n: int) -> np.ndarray:
    """A scalar or an (n,) sequence of finite values > 0, as an (n,) array."""
    refuse_booleans(f"{owner}.{key}", value)
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float)) if value is not None else None
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 1 or arr.size not in (1, n):
        raise ParameterError(f"{owner}.{key}: expected a number or {n} numbers, got {value!r}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ParameterError(f"{owner}.{key}: expected finite values > 0, got {value!r}")
    return np.broadcast_to(arr, (n,)).copy()


def check_gain(owner: str, key: str, value: Any, *, positive: bool = True) -> GainLike:
    """A scalar or per-joint gain: finite and > 0 (or >= 0). Its length is checked
    against the robot later, by :func:`broadcast_gain`.

    Returns:
        The value as given.
    """
    refuse_booleans(f"{owner}.{key}", value)
    try:
        arr = np.atleast_1d(np.asarray(value, dtype=float))
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim != 1 or arr.size == 0:
        raise ParameterError(
            f"{owner}.{key}: expected a number or a list of numbers, got {value!r}"
        )
    bad = ~np.isfinite(arr) | ((arr <= 0) if positive else (arr < 0))
    if bad.any():
        bound = "> 0" if positive else ">= 0"
        raise ParameterError(f"{owner}.{key}: expected finite values {bound}, got {value!r}")
    return value


def broadcast_gain(owner: str, key: str, value: GainLike, n: int) -> np.ndarray:
    """(n,) float array from a scalar or an n-list; ParameterError on a wrong length."""
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.size not in (1, n):
        raise ParameterError(
            f"{owner}.{key}: expected a number or {n} numbers (one per joint), got {value!r}"
        )
    return np.broadcast_to(arr, (n,)).copy()
