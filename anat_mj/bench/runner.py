"""``anat-mj bench``: a method scored on one split of a suite, through the sweep
machinery (batched, resumable, on Dask where asked), then its scorecard written.

Layout of the output folder::

    <out>/calibration-<key>.json  the detector's thresholds, from the train split (if
                             made; the key hashes the suite's content and the method)
    <out>/runs/              the sweep directory of the split's runs (results.parquet)
    <out>/scorecard.json     the figures (identical for identical runs)
    <out>/scorecard.md       the same as tables
    <out>/*.png              the plots
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from anat_mj.bench.method import Method, calibration_file
from anat_mj.bench.suite import Suite, SuiteError, split_of_seed
from anat_mj.errors import UsageError

__all__ = [
    "BenchOptions",
    "calibrate_method",
    "run_bench",
    "split_sweep",
]


@dataclass
class BenchOptions:
    """How to run (the CLI flags): the output folder, workers, Dask, resume."""

    out: Path
    split: str = "test"
    jobs: int | None = None
    scheduler: str | None = None
    resume: bool = False
    progress: bool | None = None
    batch: int | None = None


def _detectors(overrides: dict[str, Any]) -> list[dict[str, Any]]:
    fdi = overrides.setdefault("fdi", {})
    given = fdi.get("detector") or {"type": "threshold"}
    fdi["detector"] = given
    return given if isinstance(given, list) else [given]


def calibrate_method(suite: Suite, method: Method, out: Path, jobs: int | None) -> dict[str, Any]:
    """The method's overrides with a calibration: its own (checked to read no test
    seed), or one made here on the suite's fault-free train seeds."""
    from anat_mj.analysis.calibrate import calibrate_mapping

    overrides = copy.deepcopy(method.overrides)
    target = calibration_file(out, suite, method)
    if method.needs_calibration:
        if not target.is_file():
            data = {**copy.deepcopy(suite.base), **copy.deepcopy(overrides)}
            data.setdefault("name", f"{suite.label}-{method.name}")
            try:
                calibrate_mapping(
                    data, f"{suite.source} ({method.name})", suite.calibration_seeds(), target,
                    target_false_alarm_rate=suite.calibration_rate, jobs=jobs,
                )  # fmt: skip
            except UsageError as exc:  # the runs and rate are the suite's keys, not flags
                raise SuiteError(
                    f"{suite.source}: calibration_runs {suite.calibration_runs}, "
                    f"calibration_rate {suite.calibration_rate:g}: {exc}"
                ) from None
        for d in _detectors(overrides):
            if d.get("type", "threshold") == "threshold" and "threshold" not in d:
                d.setdefault("calibration", str(target.resolve()))
    for d in _detectors(overrides) if "fdi" in overrides else []:
        _check_calibration_seeds(d.get("calibration"), method)
    return overrides


def _check_calibration_seeds(path: Any, method: Method) -> None:
    """Refuse a calibration made on a test-split seed (tuning on the test split)."""
    if not isinstance(path, str) or not Path(path).is_file():
        return
    seeds = json.loads(Path(path).read_text()).get("provenance", {}).get("seeds", [])
    tested = [s for s in seeds if split_of_seed(int(s)) == "test"]
    if tested:
        raise SuiteError(
            f"--method {method.source}: its calibration {path} read test-split seeds "
            f"{tested[:3]}...; calibrate on the train split (docs/benchmark.md)"
        )


def split_sweep(suite: Suite, method: Method, split: str, overrides: dict[str, Any]) -> Any:
    """The sweep of one split: the suite's base with the method's keys, one run per
    (case, seed), each named by its case."""
    from anat_mj.sweeps.spec import parse_sweep

    runs = suite.runs(split)
    base = {**copy.deepcopy(suite.base), **copy.deepcopy(overrides)}
    base.setdefault("name", suite.label)
    data = {
        "name": f"{suite.label}-{method.name}-{split}",
        "base": base,
        "zip": {
            "name": [case.id for case, _, _ in runs],
            "faults": [[f] if (f := case.fault(onset)) else [] for case, _, onset in runs],
            "seed": [seed for _, seed, _ in runs],
            # a fault-free run is scored from its drawn onset on, as a faulty one is
            "output.score_from": [None if c.target else onset for c, _, onset in runs],
        },
    }
    return parse_sweep(data, f"{suite.source} [{split}]", Path(suite.source).parent)


def _run_sweep(sweep: Any, out: Path, options: BenchOptions) -> list[dict[str, Any]]:
    """Expand, validate and run one sweep into ``out``; its rows."""
    from anat_mj.sweeps.driver import SweepOptions, run_sweep
    from anat_mj.sweeps.results import read_results
    from anat_mj.sweeps.spec import expand
    from anat_mj.sweeps.validate import validate_points
    from anat_mj.sweeps.worker import DEFAULT_BATCH

    points, _ = expand(sweep)
    validate_points(points, sweep.source)
    sweep_options = SweepOptions(
        out=out, jobs=options.jobs, scheduler=options.scheduler, resume=options.resume,
        progress=options.progress, batch=options.batch or DEFAULT_BATCH,
    )  # fmt: skip
    if run_sweep(sweep, points, sweep_options).interrupted:
        raise KeyboardInterrupt
    return read_results(out)


def run_bench(suite: Suite, method: Method, options: BenchOptions) -> dict[str, Any]:
    """Calibrate (if needed), run the split, and write the scorecard; its mapping."""
    from anat_mj.bench.report import write_scorecard

    out = options.out
    out.mkdir(parents=True, exist_ok=True)
    overrides = calibrate_method(suite, method, out, options.jobs)
    if suite.kind == "fdi":
        sweep = split_sweep(suite, method, options.split, overrides)
        rows = _run_sweep(sweep, out / "runs", options)
        return write_scorecard(out, suite, method, options.split, rows)
    from anat_mj.bench.ftc import ftc_sweeps, twin_bands

    free = _run_sweep(ftc_sweeps(suite, method, options.split, overrides, None),
                      out / "fault_free", options)  # fmt: skip
    sweep = ftc_sweeps(suite, method, options.split, overrides, twin_bands(free))
    rows = _run_sweep(sweep, out / "runs", options)
    return write_scorecard(out, suite, method, options.split, rows, free)
