"""Domain exceptions. Every error anat-mj raises on bad input derives from
:class:`AnatError`, and its message says what was received and what was expected."""

from __future__ import annotations

import reprlib
from typing import Any

__all__ = [
    "AnatError",
    "AnatWarning",
    "CallbackOwnershipError",
    "FaultDefinitionError",
    "ModelParameterError",
    "ScenarioError",
    "SimulationDivergedError",
    "UsageError",
    "quote",
]

#: Longest quoted value in a message [characters].
QUOTE_LIMIT = 120

_REPR = reprlib.Repr()
# A few items per level and a few levels: the cost is bounded whatever the value is
# (a list of a million numbers, or a structure of shared lists that is exponential).
_REPR.maxlevel = 3
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxstring = _REPR.maxother = 60


def quote(value: Any, limit: int = QUOTE_LIMIT) -> str:
    """``repr(value)``, shortened to about ``limit`` characters for a message."""
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class AnatError(Exception):
    """Root of every anat-mj error."""


class ModelParameterError(AnatError, ValueError):
    """An invalid robot configuration or model parameter."""


class FaultDefinitionError(AnatError, ValueError):
    """A fault definition that cannot be applied to the model."""


class CallbackOwnershipError(AnatError, RuntimeError):
    """MuJoCo's process-global callbacks are already owned by a live plant."""


class ScenarioError(AnatError, ValueError):
    """An invalid scenario file; the message names the file and the key path."""


class UsageError(AnatError, ValueError):
    """A command-line option out of range, or an output path that cannot be written."""


class SimulationDivergedError(AnatError, RuntimeError):
    """The physics went non-finite or MuJoCo raised an instability warning."""


class AnatWarning(UserWarning):
    """Something anat-mj runs anyway but the user should know (a stale calibration let
    through by ``--allow-stale-calibration``, a very small timestep). The command line
    prints it as ``anat-mj: warning: ...``."""
