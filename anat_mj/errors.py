"""Domain exceptions. Every error anat-mj raises on bad input derives from
:class:`AnatError`, and its message says what was received and what was expected."""

from __future__ import annotations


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
