"""The stage contract: what observers, detectors and controllers implement and
exchange, over a leading world axis (docs/stages.md). It imports nothing of the loop,
so observers/, fdi/ and control/ sit above it and below loop/."""

from anat_mj.stages.contract import (
    TARGETS,
    ControlInput,
    Controller,
    Decision,
    Detector,
    FaultCompensation,
    Observer,
    ObserverOutput,
    OneWorld,
    ReferenceSample,
    ResidualSpec,
    Target,
    lift_input,
    world_axis,
)

__all__ = [
    "TARGETS",
    "ControlInput",
    "Controller",
    "Decision",
    "Detector",
    "FaultCompensation",
    "Observer",
    "ObserverOutput",
    "OneWorld",
    "ReferenceSample",
    "ResidualSpec",
    "Target",
    "lift_input",
    "world_axis",
]
