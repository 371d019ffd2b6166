"""Validate every run of a sweep before any starts.

``parse_scenario`` builds the MuJoCo model for each scenario (about 7 ms of its
9 ms). Two savings keep thousands of runs fast: runs that differ only in their seed
are validated once (the seed is checked on its own), and while validating, the
assembled model is built once per robot configuration and deep-copied (0.4 ms)
for every later scenario. Correctness does not depend on the cache: a copy is an
independent MjModel, equal to a fresh build.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from anat_mj.errors import ScenarioError
from anat_mj.sweep.spec import RunPoint, SweepError, canonical_json


@dataclass(frozen=True)
class ValidationStats:
    """How much validation work a sweep took."""

    runs: int
    distinct: int
    seconds: float


@contextmanager
def memoized_build() -> Iterator[None]:
    """Within the block, ``anat_mj.model.build`` returns copies of cached models."""
    import anat_mj.model as model_pkg

    original = model_pkg.build
    cache: dict[Any, Any] = {}

    def build(*args: Any, **kwargs: Any) -> Any:
        key = (args, tuple(sorted(kwargs.items())))
        if key not in cache:
            cache[key] = original(*args, **kwargs)
        return copy.deepcopy(cache[key])

    model_pkg.build = build
    try:
        yield
    finally:
        model_pkg.build = original


def _check_seed(source: str, point: RunPoint) -> None:
    seed = point.seed
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise SweepError(f"{source}: {point.label()}: seed: expected an integer >= 0, got {seed!r}")


def validate_points(points: Sequence[RunPoint], source: str) -> ValidationStats:
    """Run ``parse_scenario`` on every distinct scenario of the sweep.

    Raises:
        SweepError: The first bad run, named by its id and swept values, with the
            scenario's own message (key path, what was given and expected).
    """
    from anat_mj.scenario import parse_scenario

    t0 = time.perf_counter()
    done: set[str] = set()
    with memoized_build():
        for point in points:
            _check_seed(source, point)
            key = canonical_json({k: v for k, v in point.scenario.items() if k != "seed"})
            if key in done:
                continue
            done.add(key)
            try:
                parse_scenario(point.scenario, f"{source}: {point.label()}")
            except ScenarioError as exc:
                raise SweepError(str(exc)) from None
    return ValidationStats(len(points), len(done), time.perf_counter() - t0)
