"""Validate every run of a sweep before any starts.

``parse_scenario`` builds the MuJoCo model for each scenario (about 7 ms of its
9 ms). Two savings keep thousands of runs fast: runs that differ only in their seed
are validated once (the seed is checked on its own), and ``anat_mj.model.build``
compiles each robot configuration once per process and hands out deep copies.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from anat_mj.config.limits import Checks
from anat_mj.errors import ScenarioError
from anat_mj.sweeps.spec import RunPoint, SweepError, canonical_json, is_int

__all__ = ["ValidationStats", "validate_points"]


@dataclass(frozen=True)
class ValidationStats:
    """How much validation work a sweep took."""

    runs: int
    distinct: int
    seconds: float


def validate_points(
    points: Sequence[RunPoint],
    source: str,
    checks: Checks | None = None,
    progress: Callable[[int], None] | None = None,
) -> ValidationStats:
    """Run ``parse_scenario`` on every distinct scenario of the sweep.

    ``checks`` (limits, stale-calibration policy; None for the defaults) apply to each
    run, with the point's ``changed`` keys: a calibration that differs from the run
    only in keys the sweep sets or sweeps is a warning. The workers re-parse without
    them (anat_mj.config.limits.VALIDATED). ``progress`` (a progress bar's ``update``)
    is called with the runs covered since its last call whenever a distinct scenario
    is about to be parsed (about 9 ms each), and once at the end.

    Raises:
        SweepError: The first bad run, named by its id and swept values, with the
            scenario's own message (key path, what was given and expected).
    """
    from anat_mj.loop.validate import parse_scenario

    t0 = time.perf_counter()
    done: set[str] = set()
    shown = 0  # runs already reported to progress
    for i, point in enumerate(points):
        if not is_int(point.seed, 0):
            raise SweepError(
                f"{source}: {point.label()}: seed: expected an integer >= 0, got {point.seed!r}"
            )
        key = canonical_json({k: v for k, v in point.scenario.items() if k != "seed"})
        if key in done:
            continue
        done.add(key)
        if progress is not None and i > shown:
            progress(i - shown)
            shown = i
        try:
            run_checks = replace(checks or Checks(), swept=point.changed)
            parse_scenario(point.scenario, f"{source}: {point.label()}", checks=run_checks)
        except ScenarioError as exc:
            raise SweepError(str(exc)) from None
    if progress is not None and len(points) > shown:
        progress(len(points) - shown)
    return ValidationStats(len(points), len(done), time.perf_counter() - t0)
