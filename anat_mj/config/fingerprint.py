"""Calibration fingerprints: what a calibration's thresholds were made for.

Thresholds are a quantile of fault-free residuals, so they hold only for the scenario
that produced those residuals. :func:`fingerprint_inputs` takes from a validated
scenario, as plain data (its ``model_dump``, defaults filled in, so that leaving a key
out and writing its default are the same), every section the residuals depend on:

- ``robot`` (as its module configuration), ``timestep``, ``control_period``,
  ``initial``, ``reference``, ``sensors``, ``model_error``, ``controller``;
- ``ik`` and ``scene`` when the reference is a ``tool_path`` (they set the motion);
- ``fdi`` whatever its shape (one observer or a list of banks): every observer with its
  parameters, and every detector's ``type`` and ``startup`` (samples before it are
  not pooled), without the keys that do not move a threshold: ``calibration``,
  ``threshold``, ``persistence``, ``identification_tau``.

Left out, on purpose: ``faults`` (calibration runs are fault-free by construction, and
one calibration serves every fault scenario of a scheme), ``duration`` (the thresholds
are a per-sample quantile: a shorter run, as in tests and sweeps, samples the same
distribution; the calibrated duration stays in the provenance), ``seed`` (calibration
seeds are their own), ``name``, ``description``, ``supervisor`` (it never acts in a
fault-free run whose alarms are off) and ``output``.

A calibration file stores the inputs and their SHA-256. :func:`check_calibrations`
compares them with the scenario that loads the file and names the key paths that
differ.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from anat_mj.config.limits import Checks
from anat_mj.errors import AnatWarning, ScenarioError, quote

__all__ = [
    "FINGERPRINT_VERSION",
    "calibration_files",
    "check_calibrations",
    "differences",
    "fingerprint",
    "fingerprint_inputs",
]

FINGERPRINT_VERSION = 1

#: Top-level sections a calibration depends on (besides robot and fdi, handled apart).
_SECTIONS = (
    "timestep",
    "control_period",
    "initial",
    "reference",
    "sensors",
    "model_error",
    "controller",
)
#: Detector keys that do not change the fault-free residuals nor how they are pooled.
_DETECTOR_FREE = ("calibration", "threshold", "persistence", "identification_tau")


def _plain(value: Any) -> Any:
    """JSON-ready data, whole numbers as floats: ``kp: 2000`` and ``kp: 2000.0`` are
    the same gain (stage parameters are not typed by the schema)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    return value


def _detector_inputs(detector: Any) -> Any:
    """A detector's threshold-relevant keys (each one's, for a list of them); the
    threshold detector's ``startup`` default (0 s) written out, so that leaving it out
    and writing it agree. A value that is not a mapping is kept as it is."""
    if isinstance(detector, list):
        return [_detector_inputs(d) if isinstance(d, dict) else d for d in detector]
    if not isinstance(detector, dict):
        return detector
    out = {k: v for k, v in detector.items() if k not in _DETECTOR_FREE}
    if out.get("type") == "threshold":
        out.setdefault("startup", 0.0)
    return out


def _strip_detectors(node: Any) -> Any:
    """``node`` with the threshold-free keys dropped from every ``detector`` mapping,
    wherever it sits (``fdi.detector``, a list of them, or inside a bank)."""
    if isinstance(node, list):
        return [_strip_detectors(v) for v in node]
    if not isinstance(node, dict):
        return node
    return {
        k: _detector_inputs(v) if k == "detector" else _strip_detectors(v) for k, v in node.items()
    }


def fingerprint_inputs(scenario: Any) -> dict[str, Any]:
    """The scenario's calibration-relevant sections as plain data (module docstring)."""
    dumped = scenario.model_dump(mode="json")
    cfg = scenario.robot.configuration()
    inputs: dict[str, Any] = {
        "robot": {"trunk": cfg.trunk, "prismatic": cfg.prismatic, "wrist": cfg.wrist}
    }
    inputs.update((key, dumped.get(key)) for key in _SECTIONS)
    inputs["fdi"] = _strip_detectors(dumped.get("fdi"))
    if (dumped.get("reference") or {}).get("type") == "tool_path":
        # the IK and the obstacles shape a task-space run's motion (only there, so
        # joint-space calibrations keep their fingerprints)
        inputs["ik"], inputs["scene"] = dumped.get("ik"), dumped.get("scene")
    return _plain(inputs)


def fingerprint(scenario: Any) -> dict[str, Any]:
    """What a calibration file records: ``{version, sha256, inputs}``."""
    inputs = fingerprint_inputs(scenario)
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return {
        "version": FINGERPRINT_VERSION,
        "sha256": hashlib.sha256(text.encode()).hexdigest(),
        "inputs": inputs,
    }


def _flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(value, dict) and value:
        items = [(f"{prefix}.{k}" if prefix else str(k), v) for k, v in value.items()]
    elif isinstance(value, list) and value and any(isinstance(v, dict | list) for v in value):
        items = [(f"{prefix}[{i}]", v) for i, v in enumerate(value)]
    else:
        return {prefix: value}
    return {key: leaf for path, v in items for key, leaf in _flatten(v, path).items()}


_ABSENT = object()


def differences(made_for: dict[str, Any], here: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """``(key path, value in the calibration, value here)`` for every key that differs;
    a key missing on one side has ``_ABSENT`` there."""
    a, b = _flatten(made_for), _flatten(here)
    return [
        (k, a.get(k, _ABSENT), b.get(k, _ABSENT))
        for k in sorted(set(a) | set(b))
        if a.get(k, _ABSENT) != b.get(k, _ABSENT)
    ]


def calibration_files(scenario: Any) -> Iterator[tuple[str, Path]]:
    """``(key path, file)`` of every detector calibration the scenario names."""
    for key, value in _flatten(scenario.model_dump(mode="json").get("fdi"), "fdi").items():
        if key.endswith(".calibration") and isinstance(value, str):
            yield key, Path(value)


def _read(path: Path) -> dict[str, Any] | None:
    """The calibration document, or None if it cannot be read (the detector, built
    during validation, reports that)."""
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    return doc if isinstance(doc, dict) else None


def _matches(path: str, keys: tuple[str, ...]) -> bool:
    """Whether key path ``path`` lies under one of ``keys``, or one under it."""
    return any(
        a == b or a.startswith((b + ".", b + "["))
        for key in keys
        for a, b in ((path, key), (key, path))
    )


def _shown(value: Any) -> str:
    return "(absent)" if value is _ABSENT else quote(value, 60)


def _describe(diffs: list[tuple[str, Any, Any]], most: int = 4) -> str:
    parts = [f"{k} {_shown(a)} there, {_shown(b)} here" for k, a, b in diffs[:most]]
    more = f"; and {len(diffs) - most} more" if len(diffs) > most else ""
    return "; ".join(parts) + more


def check_calibrations(scenario: Any, source: str, checks: Checks | None = None) -> None:
    """Refuse (or warn about) a calibration made for another scenario.

    Raises:
        ScenarioError: Naming ``source``, the calibration key, the keys that differ and
            the command that re-calibrates.
    """
    checks = Checks() if checks is None else checks
    if checks.stale_calibration == "ignore" and not checks.warn:
        return
    here = None
    for key, path in calibration_files(scenario):
        doc = _read(path)
        if doc is None or "thresholds" not in doc:
            continue
        if here is None:
            here = fingerprint(scenario)
        command = _recalibrate(source, path, doc)
        recorded = doc.get("fingerprint")
        if not isinstance(recorded, dict) or not isinstance(recorded.get("inputs"), dict):
            _warn(
                checks,
                f"{source}: {key}: {path} has no fingerprint (made before anat-mj recorded "
                f"one), so it cannot be checked against this scenario; re-calibrate to "
                f"add one: {command}",
            )
            continue
        if recorded.get("sha256") == here["sha256"]:
            continue
        diffs = differences(recorded["inputs"], here["inputs"])
        if not diffs:
            continue  # same inputs, another hash: an older fingerprint version
        _stale(source, key, path, diffs, command, checks)


def _recalibrate(source: str, path: Path, doc: dict[str, Any]) -> str:
    """The command that makes a calibration for this scenario: the scenario's own file
    when ``source`` is one (``anat-mj run``), else the file the calibration was made
    from (a sweep's base)."""
    made_from = (doc.get("provenance") or {}).get("scenario")
    if Path(source).is_file():
        target = Path(source)
    elif isinstance(made_from, str):
        target = path.parent / made_from
    else:
        return "anat-mj calibrate <scenario.yaml>"
    return (
        f"anat-mj calibrate {target} (it writes {target.stem}.calibration.json next to "
        "it: name that file in fdi.detector.calibration)"
    )


def _stale(
    source: str,
    key: str,
    path: Path,
    diffs: list[tuple[str, Any, Any]],
    command: str,
    checks: Checks,
) -> None:
    own = [d for d in diffs if not _matches(d[0], checks.swept)]
    if not own:
        # A sweep varies these keys over the base's thresholds on purpose (a noise axis
        # over a calibrated base): said once, not refused.
        _warn(
            checks,
            f"{key}: {path} was calibrated for other values of "
            f"{', '.join(sorted({d[0] for d in diffs}))}, which the sweep sets or sweeps; "
            "those runs judge their residuals against thresholds made for the base",
        )
        return
    message = (
        f"{source}: {key}: {path} is stale: it was calibrated for a scenario that differs "
        f"in {len(own)} key(s): {_describe(own)}; re-calibrate: {command}, "
        "or run anyway with --allow-stale-calibration"
    )
    if checks.stale_calibration == "refuse":
        raise ScenarioError(message)
    _warn(checks, message.replace(" is stale:", " is STALE (allowed):"))


def _warn(checks: Checks, message: str) -> None:
    if checks.warn:
        warnings.warn(message, AnatWarning, stacklevel=3)
