"""The method a benchmark scores: a detector (an FDI bank) or a controller (with its
supervisor and FDI), from a method file or a ``module:Class`` stage.

A method file is YAML::

    name: momentum            # names the scorecard
    kind: detector            # detector (an fdi suite) or controller (an ftc suite)
    fdi:                      # set on every run of the suite, as in a scenario
      observer: {type: momentum}
      detector: {type: threshold, persistence: 0.02, startup: 1.0}
    # controller: {...}, supervisor: {...}   (a controller method)

A threshold detector without ``threshold`` or ``calibration`` is calibrated by the
benchmark on the suite's fault-free train seeds. ``module:Class`` names an
:class:`~anat_mj.stages.Observer` (scored with the threshold detector, calibrated so)
or a :class:`~anat_mj.stages.Controller` (docs/benchmark.md).
"""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from anat_mj.bench.suite import SuiteError
from anat_mj.config.scenario import read_yaml, resolve_relative_files

__all__ = ["KINDS", "METHOD_KEYS", "Method", "calibration_file", "load_method"]

#: What a method may be, and the suite kind that scores it.
KINDS = {"detector": "fdi", "controller": "ftc"}
METHOD_KEYS = ("name", "kind", "description", "fdi", "controller", "supervisor")
#: The threshold detector's settings for an observer given as ``module:Class``.
DEFAULT_DETECTOR = {"type": "threshold", "persistence": 0.02, "startup": 1.0}


@dataclass(frozen=True)
class Method:
    """A method to score.

    Attributes:
        name: Its name (the scorecard's).
        kind: ``detector`` or ``controller``.
        overrides: The scenario keys it sets on every run (``fdi``, ``controller``,
            ``supervisor``), relative file names resolved.
        source: The method file, or the ``module:Class`` given.
    """

    name: str
    kind: str
    overrides: dict[str, Any]
    source: str
    description: str = ""

    @property
    def needs_calibration(self) -> bool:
        """Whether some threshold detector of its banks has no threshold or calibration."""
        fdi = self.overrides.get("fdi")
        if not isinstance(fdi, dict):
            return False
        given = fdi.get("detector") or {"type": "threshold"}
        detectors = given if isinstance(given, list) else [given]
        return any(
            d.get("type", "threshold") == "threshold"
            and "threshold" not in d
            and "calibration" not in d
            for d in detectors
        )


def load_method(spec: str, suite_kind: str) -> Method:
    """A method from a file or ``module:Class``, checked against the suite's kind.

    Raises:
        SuiteError: An unreadable file, an unknown key, a class that is neither a
            detector nor a controller, or a method of the other kind than the suite's;
            the message lists the choices.
    """
    path = Path(spec)
    if path.suffix in (".yaml", ".yml") or path.is_file():
        method = _from_file(path)
    elif ":" in spec:
        method = _from_class(spec)
    else:
        raise SuiteError(
            f"--method {spec}: expected a method file (.yaml) or module:Class (an "
            "Observer or a Controller)"
        )
    wanted = next(k for k, v in KINDS.items() if v == suite_kind)
    if method.kind != wanted:
        raise SuiteError(
            f"--method {spec}: a {method.kind} does not fit a {suite_kind} suite; expected "
            f"a {wanted} (kind: {wanted})"
        )
    return method


def _from_file(path: Path) -> Method:
    if not path.is_file():
        raise SuiteError(f"--method {path}: no such method file")
    data = read_yaml(path, what="method")
    source = str(path)
    if not isinstance(data, dict):
        raise SuiteError(f"{source}: expected a mapping, got {type(data).__name__}")
    unknown = sorted(set(data) - set(METHOD_KEYS))
    if unknown:
        raise SuiteError(f"{source}: {unknown[0]}: unknown method key; expected some of "
                         f"{list(METHOD_KEYS)}")  # fmt: skip
    kind = data.get("kind")
    if kind not in KINDS:
        raise SuiteError(f"{source}: kind: expected one of {list(KINDS)}, got {kind!r}")
    if kind == "detector" and "fdi" not in data:
        raise SuiteError(f"{source}: fdi: a detector method sets fdi (observer and detector)")
    if kind == "controller" and "controller" not in data:
        raise SuiteError(f"{source}: controller: a controller method sets controller")
    overrides = {
        k: copy.deepcopy(data[k]) for k in ("fdi", "controller", "supervisor") if k in data
    }
    resolve_relative_files(overrides, path.parent)  # a calibration next to the method file
    name = str(data.get("name") or path.stem)
    return Method(name, kind, overrides, source, str(data.get("description", "")))


def _from_class(spec: str) -> Method:
    from anat_mj.config.plugins import add_scenario_dir
    from anat_mj.errors import ScenarioError
    from anat_mj.loop.registry import import_stage
    from anat_mj.stages import Controller, Detector, Observer

    add_scenario_dir(Path.cwd())  # a module next to where the command runs, as next to a scenario
    try:
        cls = import_stage(spec, "--method")
    except ScenarioError as exc:
        raise SuiteError(str(exc)) from None
    name = spec.rpartition(":")[2]
    if isinstance(cls, type) and issubclass(cls, Observer):
        fdi = {"observer": {"type": spec}, "detector": dict(DEFAULT_DETECTOR)}
        return Method(name, "detector", {"fdi": fdi}, spec)
    if isinstance(cls, type) and issubclass(cls, Controller):
        return Method(name, "controller", {"controller": {"type": spec}}, spec)
    why = (
        " (a Detector alone has no residuals: give a method file with fdi.observer and "
        "fdi.detector)"
        if isinstance(cls, type) and issubclass(cls, Detector)
        else ""
    )
    raise SuiteError(
        f"--method {spec}: {getattr(cls, '__name__', cls)!s} is not a detector or a "
        f"controller{why}; expected a subclass of anat_mj.stages.Observer (a detector) or "
        "anat_mj.stages.Controller (a controller), or a method file"
    )


def calibration_file(out: Path, suite: Any, method: Method) -> Path:
    """Where the benchmark keeps the thresholds it calibrated: named by what they
    depend on (the suite's content and the method's keys), so that a changed method
    is calibrated afresh and a resumed one reuses its file."""
    key = json.dumps([suite.content_hash, method.overrides], sort_keys=True, default=str)
    return out / f"calibration-{hashlib.sha256(key.encode()).hexdigest()[:12]}.json"
