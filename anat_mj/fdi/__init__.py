"""Residual evaluation and decision: thresholds, persistence, isolation (the response
to an isolation, identification included, is :mod:`anat_mj.ftc`).

``DETECTORS`` maps scenario names to detector classes; see docs/observers.md.
"""

from __future__ import annotations

from anat_mj.fdi.detector import ThresholdDetector
from anat_mj.fdi.thresholds import (
    calibrate_thresholds,
    calibration_path,
    eq423_bound,
    load_calibration,
    resolve_thresholds,
    save_calibration,
)
from anat_mj.stages import Detector

DETECTORS: dict[str, type[Detector]] = {"threshold": ThresholdDetector}

__all__ = [
    "DETECTORS",
    "ThresholdDetector",
    "calibrate_thresholds",
    "calibration_path",
    "eq423_bound",
    "load_calibration",
    "resolve_thresholds",
    "save_calibration",
]
