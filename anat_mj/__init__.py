"""anat-mj: a MuJoCo physics-in-the-loop testbench for fault detection and isolation
and fault-tolerant control of the modular ANAT manipulator.

The Python API (numpydoc in each function)::

    import anat_mj
    scenario = anat_mj.load("scenarios/examples/sensor_bias.yaml", overrides={"duration": 8.0})
    r = anat_mj.run(scenario, seed=3)
    r.summary, r.to_pandas(), r.joint("q"), r.plot(), r.show(), r.save("runs/mine")
    s = anat_mj.sweep("scenarios/sweeps/ci_small.yaml", jobs=2); s.to_pandas()

The names are imported on first use, so ``import anat_mj`` (and the CLI) stays light.
``anat_mj.sweep`` is :func:`anat_mj.api.sweep`; the sweep machinery is the package
:mod:`anat_mj.sweeps` (a subpackage named ``sweep`` would replace the function: Python
sets a package's attribute to its subpackage when that is imported).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

__all__ = [
    "FaultOutcome",
    "RunInterrupted",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "Summary",
    "SweepResult",
    "__version__",
    "load",
    "run",
    "sweep",
]

_LAZY = {
    "load": "anat_mj.api",
    "run": "anat_mj.api",
    "sweep": "anat_mj.api",
    "SweepResult": "anat_mj.api",
    "RunInterrupted": "anat_mj.loop.interrupt",
    "RunResult": "anat_mj.loop.result",
    "Summary": "anat_mj.loop.result",
    "FaultOutcome": "anat_mj.loop.result",
    "Scenario": "anat_mj.config.scenario",
    "ScenarioError": "anat_mj.errors",
}

if TYPE_CHECKING:  # pragma: no cover
    from anat_mj.api import SweepResult, load, run, sweep
    from anat_mj.config.scenario import Scenario
    from anat_mj.errors import ScenarioError
    from anat_mj.loop.interrupt import RunInterrupted
    from anat_mj.loop.result import FaultOutcome, RunResult, Summary


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'anat_mj' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
