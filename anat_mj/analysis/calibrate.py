"""Threshold calibration from fault-free seeded runs (``anat-mj calibrate``).

The scenario is run ``runs`` times with its faults removed and its detector's
alarms disabled, on seeds ``seed0 .. seed0 + runs − 1``. The residual samples after
the detector's ``startup`` time are pooled, and each residual's threshold is the
(1 − p) quantile times a margin (:func:`anat_mj.fdi.thresholds.calibrate_thresholds`).
The result is written next to the scenario as ``<stem>.calibration.json``; the
scenario then uses it with ``fdi.detector.calibration: <stem>.calibration.json``.
The file records the scenario's fingerprint (anat_mj/config/fingerprint.py), so that loading
it into a scenario it was not made for is refused. Whether the runs asked for can
resolve the target rate is checked before any of them starts.
"""

from __future__ import annotations

import copy
import math
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.config.fingerprint import fingerprint
from anat_mj.config.limits import VALIDATED, Checks
from anat_mj.config.scenario import Scenario, read_yaml
from anat_mj.errors import ScenarioError, UsageError
from anat_mj.loop.validate import parse_scenario

__all__ = [
    "calibrate",
    "calibrate_mapping",
    "check_resolvable",
    "fault_free_variant",
    "pooled_samples",
]

#: Threshold used while calibrating: high enough that no alarm ever fires.
_NEVER = 1e30


def fault_free_variant(data: dict[str, Any], source: str) -> dict[str, Any]:
    """The scenario mapping with no faults and a detector that never alarms."""
    if not isinstance(data.get("fdi"), dict):
        raise ScenarioError(f"{source}: fdi: calibration needs an observer and a detector")
    variant = copy.deepcopy(data)
    variant["faults"] = []
    given = variant["fdi"].get("detector")
    listed = isinstance(given, list)
    detectors = [dict(d or {"type": "threshold"}) for d in (given if listed else [given])]
    for detector in detectors:
        detector.pop("calibration", None)
        detector["threshold"] = _NEVER
    variant["fdi"]["detector"] = detectors if listed else detectors[0]
    return variant


def detector_startup(data: dict[str, Any]) -> float:
    """The detector's ``startup`` [s]; for a list of detectors (one per bank), the
    latest one: every bank's samples are pooled from the same ticks, and one file
    holds every bank's thresholds."""
    given = data["fdi"].get("detector")
    detectors = given if isinstance(given, list) else [given]
    return max(float((d or {}).get("startup", 0.0)) for d in detectors)


def _residuals(args: tuple[dict[str, Any], str, int]) -> tuple[list[str], np.ndarray]:
    from anat_mj.loop.runner import run_scenario

    data, source, seed = args
    scenario = parse_scenario(data, source, checks=VALIDATED)  # checked before the pool
    result = run_scenario(scenario, seed=seed)
    if result.status != "ok":
        raise ScenarioError(f"{source}: fault-free calibration run with seed {seed} diverged")
    names = sorted(k.removeprefix("residual.") for k in result.columns if k.startswith("residual."))
    startup = detector_startup(data)
    keep = result.columns["t"] >= startup
    block = np.stack([result.columns[f"residual.{n}"][keep] for n in names], axis=1)
    return names, block


def pooled_samples(scenario: Scenario, startup: float) -> int:
    """Residual samples one run adds to the pool: its ticks at ``t >= startup`` (the
    run's times are ``k * period``, k = 0 .. steps − 1, as in the runner)."""
    period = scenario.timestep * scenario.substeps
    return int(np.count_nonzero(np.arange(scenario.steps) * period >= startup))


def check_resolvable(scenario: Scenario, startup: float, runs: int, rate: float) -> None:
    """Refuse, before any run, ``runs`` whose pooled samples cannot resolve ``rate``
    (the quantile needs at least 1 / rate samples per residual).

    Raises:
        UsageError: Naming ``--runs`` and ``--rate``, and the ``--runs`` that would do.
    """
    per_run = pooled_samples(scenario, startup)
    need = math.ceil(1 / rate)
    if runs * per_run >= need:
        return
    if per_run == 0:
        raise UsageError(
            f"--runs {runs}: a run of {scenario.duration:g} s keeps no sample after the "
            f"detector's startup {startup:g} s; expected a duration longer than startup"
        )
    raise UsageError(
        f"--runs {runs}, --rate {rate:g}: {runs} run(s) of {per_run} samples (after the "
        f"detector's startup {startup:g} s) give {runs * per_run} samples per residual, "
        f"which cannot resolve a rate of {rate:g}; expected at least {need}: use --runs "
        f"{math.ceil(need / per_run)} or more, or a larger --rate"
    )


def calibrate(
    path: str | Path,
    *,
    runs: int = 20,
    seed0: int = 1000,
    target_false_alarm_rate: float = 1e-5,
    margin: float = 1.2,
    jobs: int | None = None,
    checks: Checks | None = None,
) -> Path:
    """Calibrate the thresholds of a scenario's detector and write the file.

    Args:
        path: The scenario YAML.
        runs: Number of fault-free seeded runs.
        seed0: First seed; calibration seeds are kept apart from evaluation seeds.
        target_false_alarm_rate: Per-sample exceedance probability p.
        margin: Multiplier (≥ 1) on the quantile.
        jobs: Worker processes (default: all cores).
        checks: Validation limits (anat_mj.config.limits.Checks); None for the defaults.

    Returns:
        The calibration file's path.
    """
    from anat_mj.fdi.thresholds import calibration_path

    path = Path(path)
    if runs < 1:
        raise ScenarioError(f"--runs: expected >= 1, got {runs}")
    return calibrate_mapping(
        read_yaml(path),
        str(path),
        list(range(seed0, seed0 + runs)),
        calibration_path(path),
        target_false_alarm_rate=target_false_alarm_rate,
        margin=margin,
        jobs=jobs,
        checks=checks,
    )


def calibrate_mapping(
    data: dict[str, Any],
    source: str,
    seeds: list[int],
    out: Path,
    *,
    target_false_alarm_rate: float = 1e-5,
    margin: float = 1.2,
    jobs: int | None = None,
    checks: Checks | None = None,
) -> Path:
    """:func:`calibrate` on a scenario mapping (relative file names already resolved)
    and these seeds, written to ``out`` (the benchmark calibrates on its train split).

    Returns:
        ``out``.
    """
    from anat_mj.fdi.thresholds import calibrate_thresholds, save_calibration

    variant = fault_free_variant(data, source)
    # Validate once, and check the pool can resolve the rate, before starting workers.
    scenario = parse_scenario(variant, source, checks=checks)
    startup = detector_startup(variant)
    check_resolvable(scenario, startup, len(seeds), target_false_alarm_rate)
    tasks = [(variant, source, s) for s in seeds]
    with ProcessPoolExecutor(max_workers=min(jobs or os.cpu_count() or 1, len(seeds))) as pool:
        results = list(pool.map(_residuals, tasks))
    names = results[0][0]
    samples = np.concatenate([block for _, block in results], axis=0)
    thresholds = calibrate_thresholds(samples, target_false_alarm_rate, margin)
    return save_calibration(
        out,
        names,
        thresholds,
        seeds=list(seeds),
        duration=float(variant["duration"]),
        target_false_alarm_rate=target_false_alarm_rate,
        margin=margin,
        scenario=Path(source).name,
        samples_per_residual=int(samples.shape[0]),
        max_fault_free=[float(v) for v in samples.max(axis=0)],
        fingerprint=fingerprint(scenario),
    )
