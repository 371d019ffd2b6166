"""Batch scenario sweeps: expansion, validation, local and Dask execution, results.

Typical use (what ``anat-mj sweep`` does)::

    sweep = load_sweep("scenarios/sweeps/ci_small.yaml")
    points, _ = expand(sweep)
    validate_points(points, sweep.source)
    run_sweep(sweep, points, SweepOptions(out=Path("sweeps/ci_small"), jobs=2))

docs/sweeps.md describes the sweep file, the results table and the CLI.
"""

from anat_mj.sweep.driver import SweepOptions, SweepReport, run_sweep
from anat_mj.sweep.spec import RunPoint, Sweep, SweepError, expand, load_sweep, parse_sweep
from anat_mj.sweep.validate import validate_points

__all__ = [
    "RunPoint",
    "Sweep",
    "SweepError",
    "SweepOptions",
    "SweepReport",
    "expand",
    "load_sweep",
    "parse_sweep",
    "run_sweep",
    "validate_points",
]
