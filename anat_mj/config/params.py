"""Checks shared by every stage's numeric parameters."""

from __future__ import annotations

from anat_mj.errors import ScenarioError


def refuse_booleans(label: str, value: object) -> None:
    """Raise ScenarioError if ``value`` is a boolean or a sequence holding one.

    numpy (and float()) read ``true`` as 1.0, so ``kp: [true, 5.8]`` would otherwise
    pass as a gain of 1.

    Args:
        label: The key path for the message (``pd.kp``).
        value: The parameter as given in the scenario.
    """
    items = value if isinstance(value, list | tuple) else [value]
    if any(isinstance(v, bool) for v in items):
        raise ScenarioError(f"{label}: expected numbers, not booleans, got {value!r}")
