"""Stage registry: scenario names → classes, and ``module:Class`` for user stages.

Built-in names: controllers ``pd``, ``computed_torque``, ``smc_ftc``,
``stw_sosm_ftc`` and the passive ``smc`` and ``stw_sosm``; observers ``hgo``,
``hgo_exp``, ``stw_uio``, ``stw_tosmo``, ``momentum``, ``kalman``; detector
``threshold``. A user's class is named ``package.module:ClassName`` and must derive
from the matching base in :mod:`anat_mj.stages` (docs/extending.md). Its module is
looked for next to the scenario file first, then on the Python path.
"""

from __future__ import annotations

import importlib
import importlib.machinery
import re
import sys
from dataclasses import dataclass, field
from typing import Any

from anat_mj.config.plugins import PLUGIN_PATH_ENV, add_scenario_dir, scenario_dirs
from anat_mj.config.scenario import StageConfig
from anat_mj.config.suggest import did_you_mean, parameters_of
from anat_mj.errors import AnatError, ScenarioError
from anat_mj.model.nominal import NominalModel
from anat_mj.stages import Controller, Detector, Observer


def _builtin(kind: str) -> dict[str, type]:
    if kind == "controller":
        from anat_mj.control import CONTROLLERS as KNOWN
    elif kind == "observer":
        from anat_mj.observers import OBSERVERS as KNOWN
    else:
        from anat_mj.fdi import DETECTORS as KNOWN
    return dict(KNOWN)


__all__ = [
    "PLUGIN_PATH_ENV",
    "Bank",
    "Stages",
    "add_scenario_dir",
    "import_stage",
    "instantiate_stages",
    "resolve",
    "scenario_dirs",
]

_BASES: dict[str, type] = {"controller": Controller, "observer": Observer, "detector": Detector}


def _import(module_name: str, key: str) -> Any:
    """Import a stage's module from the scenarios' folders, else from the Python path.

    Raises:
        ScenarioError: Naming ``key`` and every place looked in.
    """
    top = module_name.split(".")[0]
    for folder in scenario_dirs():
        if importlib.machinery.PathFinder.find_spec(top, [folder]) is None:
            continue
        sys.path.insert(0, folder)  # only while importing: the module lives on in sys.modules
        try:
            return importlib.import_module(module_name)
        except ImportError as exc:
            raise ScenarioError(
                f"{key}: cannot import module {module_name!r} from {folder}: {exc}"
            ) from None
        finally:
            sys.path.remove(folder)
    try:
        return importlib.import_module(module_name)
    except ImportError as exc:
        shown = [p or "." for p in sys.path[:6]] + (["..."] if len(sys.path) > 6 else [])
        looked = ", ".join(scenario_dirs()) or "(no scenario folder)"
        raise ScenarioError(
            f"{key}: cannot import module {module_name!r}: {exc}; looked next to the "
            f"scenario ({looked}), then on the Python path ({', '.join(shown)}); expected "
            f"{top}.py or a {top}/ package in one of them"
        ) from None


def import_stage(name: str, key: str) -> Any:
    """The object ``module:Attr`` names, its module looked for as a stage's is.

    Raises:
        ScenarioError: Naming ``key``: no such module or attribute.
    """
    module_name, _, attr = name.partition(":")
    obj = getattr(_import(module_name, key), attr, None)
    if obj is None:
        raise ScenarioError(f"{key}: module {module_name!r} has no attribute {attr!r}")
    return obj


def resolve(kind: str, name: str, key: str) -> type:
    """The class for a stage name; ``key`` is the scenario key path for errors."""
    base = _BASES[kind]
    if ":" in name:
        cls = import_stage(name, key)
    else:
        known = _builtin(kind)
        if name not in known:
            raise ScenarioError(
                f"{key}: unknown {kind} {name!r}; expected one of {sorted(known)} or 'module:Class'"
            )
        cls = known[name]
    if not (isinstance(cls, type) and issubclass(cls, base)):
        raise ScenarioError(f"{key}: {name!r} is not a subclass of anat_mj.stages.{base.__name__}")
    return cls


def _make(kind: str, config: StageConfig, key: str) -> Any:
    name = config.type
    cls = resolve(kind, name, f"{key}.type")
    try:
        return cls(**config.params())
    except AnatError as exc:  # before ValueError: domain errors keep their message
        raise ScenarioError(f"{key}: {exc}") from None
    except (TypeError, ValueError) as exc:
        # a "did you mean" for ``unexpected keyword argument 'kpp'``, from cls's parameters
        match = re.search(r"unexpected keyword argument '(\w+)'", str(exc))
        hint = "" if match is None else did_you_mean(match.group(1), parameters_of(cls))
        raise ScenarioError(f"{key}: bad parameters for {name!r}: {exc}{hint}") from None


@dataclass
class Bank:
    """One FDI bank of a run: an observer and the detector of its residuals."""

    observer: Observer
    detector: Detector


@dataclass
class Stages:
    """The stage instances of one run."""

    controller: Controller
    banks: list[Bank] = field(default_factory=list)

    @property
    def observer(self) -> Observer | None:
        """The first bank's observer (the one whose estimates the controller uses)."""
        return self.banks[0].observer if self.banks else None

    @property
    def detector(self) -> Detector | None:
        """The first bank's detector."""
        return self.banks[0].detector if self.banks else None


def instantiate_stages(scenario: Any, source: str, nominal: NominalModel) -> Stages:
    """Build fresh stage instances for a run; raise ScenarioError naming the key."""
    try:
        controller = _make("controller", scenario.controller, "controller")
        banks = []
        for cfg in scenario.fdi.banks() if scenario.fdi is not None else []:
            observer = _make("observer", cfg.observer, cfg.observer_key)
            banks.append(Bank(observer, _make("detector", cfg.detector, cfg.detector_key)))
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    return Stages(controller=controller, banks=banks)
