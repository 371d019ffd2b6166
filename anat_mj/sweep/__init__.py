"""Batch scenario sweeps: expansion, validation, local and Dask execution, results.

Typical use (what ``anat-mj sweep`` does)::

    sweep = load_sweep("scenarios/sweeps/ci_small.yaml")
    points, _ = expand(sweep)
    validate_points(points, sweep.source)
    run_sweep(sweep, points, SweepOptions(out=Path("sweeps/ci_small"), jobs=2))

docs/sweeps.md describes the sweep file, the results table and the CLI. Calling the
package, ``anat_mj.sweep(path, jobs=2)``, is :func:`anat_mj.api.sweep`.
"""

import sys
import types
from typing import Any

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


class _CallablePackage(types.ModuleType):
    """``anat_mj.sweep`` is this package *and* the API's ``anat_mj.sweep(...)``: Python
    sets a parent package's attribute to its subpackage when that is imported, so the
    function and the package share the name only if the package itself can be called."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from anat_mj.api import sweep

        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallablePackage
