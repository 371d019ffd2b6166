"""Run-size limits, checked when a scenario is validated, before anything is allocated.

A scenario's size is known from its ``duration`` and ``timestep`` alone: the physics
steps it will take, and the bytes its recorded columns will hold. Both are estimated
here and refused past a limit (docs/scenarios.md, "Limits"):

- more than :data:`MAX_STEPS` physics steps (``duration / timestep``; 10⁷ is about
  2.8 h of simulated time at 1 ms, tens of minutes of wall time), unless the user lifts
  the limit (``anat-mj run --max-steps N``, ``--max-steps 0`` for none);
- recorded columns estimated at more than :data:`MEMORY_FRACTION` of the machine's
  available memory (never lifted: such a run cannot finish here).

A timestep below :data:`SMALL_TIMESTEP` is run, with a warning saying why it is unusual.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Any, Literal

from anat_mj.errors import AnatWarning, ScenarioError

__all__ = [
    "MAX_STEPS",
    "MEMORY_FRACTION",
    "SMALL_TIMESTEP",
    "VALIDATED",
    "Checks",
    "available_memory",
    "check_run_size",
    "recorded_bytes",
]

#: Default most physics steps of one run (``duration / timestep``).
MAX_STEPS = 10_000_000
#: Largest share of the available memory that a run's recorded columns may take; the
#: columns are copied once when the run ends (RunResult.columns) and again on writing.
MEMORY_FRACTION = 0.5
#: Timesteps below this [s] are warned about: MuJoCo's default is 2 ms and the ANAT
#: models, observers and gains are tuned at 1 ms; 10 µs already costs 10⁵ steps per
#: simulated second with no gain in accuracy for these dynamics.
SMALL_TIMESTEP = 1e-5

StalePolicy = Literal["refuse", "warn", "ignore"]


@dataclass(frozen=True)
class Checks:
    """How strict validation is, beyond the schema.

    Attributes:
        max_steps: Most physics steps of a run; None for no limit.
        stale_calibration: A calibration made for another scenario (its fingerprint
            differs): ``refuse`` (ScenarioError), ``warn`` (an AnatWarning), ``ignore``.
        swept: Key paths that a sweep sets or sweeps: a calibration whose fingerprint
            differs only in these is a warning (the sweep means to vary them over
            fixed thresholds), whatever ``stale_calibration`` says.
        warn: Emit warnings at all (off where a worker re-validates a checked run).
        robot: Run the checks against the robot (``check_against_robot``: joints,
            limits, timing, stages; about 5 ms a run, a model built and stages reset).
            Off where a worker re-parses a run that was checked in full before.
    """

    max_steps: int | None = MAX_STEPS
    stale_calibration: StalePolicy = "refuse"
    swept: tuple[str, ...] = field(default_factory=tuple)
    warn: bool = True
    robot: bool = True


#: For a scenario that was already validated in full (a sweep or calibration worker
#: re-parsing it): no limit, no stale refusal, no repeated warning, and the checks
#: against the robot not repeated (the schema still is: it makes the Scenario).
VALIDATED = Checks(max_steps=None, stale_calibration="ignore", warn=False, robot=False)


def available_memory() -> int | None:
    """Memory available to a new allocation [bytes] (Linux ``MemAvailable``), or None
    where it cannot be told."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def recorded_bytes(scenario: Any) -> int:
    """Estimate of the bytes a run's columns hold at their peak [bytes].

    Per control tick (record/columns.py): the time, eight float signals per joint, one
    float per fault, and per residual a float residual and threshold and a boolean
    alarm. Residuals are counted as two per joint per observer bank (the built-in banks
    have one per joint; a user's may have more). The columns exist twice at the end of
    a run (the recorder and RunResult.columns), hence the factor 2.
    """
    cfg = scenario.robot.configuration()
    n = cfg.trunk + int(cfg.prismatic) + 3 * int(cfg.wrist)
    observer = getattr(scenario.fdi, "observer", None)  # one bank, or a list of them
    banks = len(observer) if isinstance(observer, list | tuple) else int(scenario.fdi is not None)
    residuals = 2 * n * banks
    per_tick = 8 * (1 + 8 * n + len(scenario.faults)) + 17 * residuals
    return 2 * per_tick * scenario.steps


def _gib(nbytes: float) -> str:
    return f"{nbytes / 2**30:.3g} GiB"


def check_run_size(scenario: Any, source: str, checks: Checks | None = None) -> None:
    """Refuse a run too long or too large for this machine, before it allocates.

    Raises:
        ScenarioError: Naming ``duration`` and ``timestep``, the estimate and the limit.
    """
    checks = Checks() if checks is None else checks
    duration, timestep = scenario.duration, scenario.timestep
    steps = duration / timestep
    given = f"duration {duration:g} s at timestep {timestep:g} s"
    if checks.max_steps is not None and steps > checks.max_steps:
        raise ScenarioError(
            f"{source}: duration, timestep: {given} is {steps:.3g} physics steps; expected "
            f"at most {checks.max_steps:.3g} (the run would take hours or more): shorten "
            f"duration, raise timestep, or lift the limit with --max-steps "
            f"{math.ceil(steps)} (0: no limit)"
        )
    need, available = recorded_bytes(scenario), available_memory()
    if available is not None and need > MEMORY_FRACTION * available:
        raise ScenarioError(
            f"{source}: duration, timestep: {given} records {scenario.steps:.3g} ticks, "
            f"about {_gib(need)} of columns; expected at most {_gib(MEMORY_FRACTION * available)}"
            f" ({MEMORY_FRACTION:.0%} of the {_gib(available)} available): shorten duration "
            "or raise control_period"
        )
    if checks.warn and timestep < SMALL_TIMESTEP:
        warnings.warn(
            f"{source}: timestep: {timestep:g} s is below {SMALL_TIMESTEP:g} s "
            f"({steps:.3g} physics steps); MuJoCo's default is 2 ms and these models are "
            "tuned at 1 ms, so this mostly costs time",
            AnatWarning,
            stacklevel=2,
        )
