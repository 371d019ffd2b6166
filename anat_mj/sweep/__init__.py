"""Batch scenario sweeps: expansion, validation, local and Dask execution, results.

Typical use (what ``anat-mj sweep`` does)::

    sweep = load_sweep("scenarios/sweeps/ci_small.yaml")
    points, _ = expand(sweep)
    validate_points(points, sweep.source)
    run_sweep(sweep, points, SweepOptions(out=Path("sweeps/ci_small"), jobs=2))

docs/sweeps.md describes the sweep file, the results table and the CLI. Calling the
package, ``anat_mj.sweep(path, jobs=2)``, is :func:`anat_mj.api.sweep`.
"""

from __future__ import annotations

import importlib
import sys
import types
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
#: imports ``anat_mj.sweep.executors`` and ``anat_mj.sweep.worker`` only, does not
#: load the driver's results table (pyarrow) and expansion code at its start.
_LAZY = {
    "SweepOptions": "anat_mj.sweep.driver",
    "SweepReport": "anat_mj.sweep.driver",
    "run_sweep": "anat_mj.sweep.driver",
    "RunPoint": "anat_mj.sweep.spec",
    "Sweep": "anat_mj.sweep.spec",
    "SweepError": "anat_mj.sweep.spec",
    "expand": "anat_mj.sweep.spec",
    "load_sweep": "anat_mj.sweep.spec",
    "parse_sweep": "anat_mj.sweep.spec",
    "validate_points": "anat_mj.sweep.validate",
}

if TYPE_CHECKING:  # pragma: no cover
    from anat_mj.sweep.driver import SweepOptions, SweepReport, run_sweep
    from anat_mj.sweep.spec import RunPoint, Sweep, SweepError, expand, load_sweep, parse_sweep
    from anat_mj.sweep.validate import validate_points


class _CallablePackage(types.ModuleType):
    """``anat_mj.sweep`` is this package *and* the API's ``anat_mj.sweep(...)``: Python
    sets a parent package's attribute to its subpackage when that is imported, so the
    function and the package share the name only if the package itself can be called."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        from anat_mj.api import sweep

        return sweep(*args, **kwargs)

    def __getattr__(self, name: str) -> Any:
        if name in _LAZY:
            value = getattr(importlib.import_module(_LAZY[name]), name)
            setattr(self, name, value)
            return value
        raise AttributeError(f"module {self.__name__!r} has no attribute {name!r}")

    def __dir__(self) -> list[str]:
        return sorted({*super().__dir__(), *__all__})


sys.modules[__name__].__class__ = _CallablePackage
