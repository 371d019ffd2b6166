"""Threshold calibration from fault-free seeded runs (``anat-mj calibrate``).

The scenario is run ``runs`` times with its faults removed and its detector's
alarms disabled, on seeds ``seed0 .. seed0 + runs − 1``. The residual samples after
the detector's ``startup`` time are pooled, and each residual's threshold is the
(1 − p) quantile times a margin (:func:`anat_mj.fdi.thresholds.calibrate_thresholds`).
The result is written next to the scenario as ``<stem>.calibration.json``; the
scenario then uses it with ``fdi.detector.calibration: <stem>.calibration.json``.
"""

from __future__ import annotations

import copy
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.errors import ScenarioError
from anat_mj.scenario import parse_scenario, read_yaml

#: Threshold used while calibrating: high enough that no alarm ever fires.
_NEVER = 1e30


def fault_free_variant(data: dict[str, Any], source: str) -> dict[str, Any]:
    """The scenario mapping with no faults and a detector that never alarms."""
    if not isinstance(data.get("fdi"), dict):
        raise ScenarioError(f"{source}: fdi: calibration needs an observer and a detector")
    variant = copy.deepcopy(data)
    variant["faults"] = []
    detector = dict(variant["fdi"].get("detector") or {"type": "threshold"})
    detector.pop("calibration", None)
    detector["threshold"] = _NEVER
    variant["fdi"]["detector"] = detector
    return variant


def _residuals(args: tuple[dict[str, Any], str, int]) -> tuple[list[str], np.ndarray]:
    from anat_mj.runner import run_scenario

    data, source, seed = args
    scenario = parse_scenario(data, source)
    result = run_scenario(scenario, seed=seed)
    if result.status != "ok":
        raise ScenarioError(f"{source}: fault-free calibration run with seed {seed} diverged")
    names = sorted(k.removeprefix("residual.") for k in result.columns if k.startswith("residual."))
    startup = float((data["fdi"].get("detector") or {}).get("startup", 0.0))
    keep = result.columns["t"] >= startup
    block = np.stack([result.columns[f"residual.{n}"][keep] for n in names], axis=1)
    return names, block


def calibrate(
    path: str | Path,
    *,
    runs: int = 20,
    seed0: int = 1000,
    target_false_alarm_rate: float = 1e-5,
    margin: float = 1.2,
    jobs: int | None = None,
) -> Path:
    """Calibrate the thresholds of a scenario's detector and write the file.

    Args:
        path: The scenario YAML.
        runs: Number of fault-free seeded runs.
        seed0: First seed; calibration seeds are kept apart from evaluation seeds.
        target_false_alarm_rate: Per-sample exceedance probability p.
        margin: Multiplier (≥ 1) on the quantile.
        jobs: Worker processes (default: all cores).

    Returns:
        The calibration file's path.
    """
    from anat_mj.fdi.thresholds import calibrate_thresholds, calibration_path, save_calibration

    path = Path(path)
    source = str(path)
    if runs < 1:
        raise ScenarioError(f"--runs: expected >= 1, got {runs}")
    variant = fault_free_variant(read_yaml(path), source)
    parse_scenario(variant, source)  # validate once before starting workers
    seeds = list(range(seed0, seed0 + runs))
    tasks = [(variant, source, s) for s in seeds]
    with ProcessPoolExecutor(max_workers=jobs or os.cpu_count() or 1) as pool:
        results = list(pool.map(_residuals, tasks))
    names = results[0][0]
    samples = np.concatenate([block for _, block in results], axis=0)
    thresholds = calibrate_thresholds(samples, target_false_alarm_rate, margin)
    return save_calibration(
        calibration_path(path),
        names,
        thresholds,
        seeds=seeds,
        duration=float(variant["duration"]),
        target_false_alarm_rate=target_false_alarm_rate,
        margin=margin,
        scenario=path.name,
        samples_per_residual=int(samples.shape[0]),
        max_fault_free=[float(v) for v in samples.max(axis=0)],
    )
