"""Batch scenario sweeps: expansion, validation, local and Dask execution, results.

Typical use (what ``anat-mj sweep`` does)::

    sweep = load_sweep("scenarios/sweeps/ci_small.yaml")
    points, _ = expand(sweep)
    validate_points(points, sweep.source)
    run_sweep(sweep, points, SweepOptions(out=Path("sweeps/ci_small"), jobs=2))

docs/sweeps.md describes the sweep file, the results table and the CLI. The API's
``anat_mj.sweep(path, jobs=2)`` is :func:`anat_mj.api.sweep`, which runs this.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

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

#: Where each name lives; imported on first use, so that a worker process, which
#: imports ``anat_mj.sweeps.executors`` and ``anat_mj.sweeps.worker`` only, does not
#: load the driver's results table (pyarrow) and expansion code at its start.
_LAZY = {
    name: f"anat_mj.sweeps.{module}"
    for module, names in {
        "driver": ("SweepOptions", "SweepReport", "run_sweep"),
        "spec": ("RunPoint", "Sweep", "SweepError", "expand", "load_sweep", "parse_sweep"),
        "validate": ("validate_points",),
    }.items()
    for name in names
}

if TYPE_CHECKING:  # pragma: no cover
    from anat_mj.sweeps.driver import SweepOptions, SweepReport, run_sweep
    from anat_mj.sweeps.spec import RunPoint, Sweep, SweepError, expand, load_sweep, parse_sweep
    from anat_mj.sweeps.validate import validate_points


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
