"""Scenario files: YAML → a frozen :class:`Scenario`, the schema pass of validation.

YAML is read by :func:`anat_mj.config.yaml_io.read_yaml` (a safe loader that also refuses a
key given twice; re-exported here). Validation happens at this boundary, in two
passes: the schema (types, ranges, unknown keys, via pydantic; :func:`parse_schema`,
here), then the checks that need the robot (joint names, joint limits, stage
parameters, each stage built and reset once; :func:`anat_mj.loop.build.check_against_robot`).
:func:`anat_mj.loop.validate.parse_scenario` and ``load_scenario`` run both, and are
what every caller uses to load a scenario. Any failure raises
:class:`~anat_mj.errors.ScenarioError` whose message names the file, the key path
(``faults[1].onset``), what was given and what was expected. Nothing is run or written
before a scenario has passed both.

Every key and its default: docs/scenarios.md.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Annotated, Any, Literal, NamedTuple

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from anat_mj.config.limits import Checks, check_run_size
from anat_mj.config.plugins import add_scenario_dir
from anat_mj.config.reference import (
    Hold,
    MultiSine,
    Quintic,
    Reference,
    Sine,
    Step,
    ToolPathReference,
)
from anat_mj.config.suggest import did_you_mean, keys_at
from anat_mj.config.yaml_io import read_yaml as read_yaml  # re-exported
from anat_mj.errors import ScenarioError, quote
from anat_mj.faults import FaultSpec, resolved_id
from anat_mj.faults.triggers import TRIGGER_TAGS
from anat_mj.model import CHECKED_IN, Configuration, ModuleChain, ModuleChainError

__all__ = [
    "BankConfig",
    "BoxConfig",
    "ControllerConfig",
    "DetectorConfig",
    "FdiConfig",
    "IkConfig",
    "InitialState",
    "ModelError",
    "Output",
    "RobotConfig",
    "Scenario",
    "SceneConfig",
    "Sensors",
    "SphereConfig",
    "StageConfig",
    "SupervisorConfig",
    "format_key_path",
    "parse_schema",
    "resolve_relative_files",
]

_STRICT = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)
ScalarOrJoints = float | dict[str, float] | None


class RobotConfig(BaseModel):
    """Which arm: a checked-in name, a module configuration, or a module list."""

    model_config = _STRICT
    model: Literal["anat7", "anat5", "anat3_planar"] | None = None
    trunk: int | None = Field(None, ge=1, le=32)
    prismatic: bool = True
    wrist: bool = True
    modules: list[str] | None = None

    @model_validator(mode="after")
    def _one_description(self) -> RobotConfig:
        """A checked-in ``model`` fixes the modules: a differing trunk, prismatic or
        wrist next to it would be ignored, so it is an error."""
        if self.modules is not None:
            return self._check_modules()
        if self.model is None:
            return self
        cfg = CHECKED_IN[self.model]
        set_here = self.model_fields_set & {"trunk", "prismatic", "wrist"}
        if any(getattr(self, k) not in (None, getattr(cfg, k)) for k in set_here):
            raise ValueError(
                f"expected either model or trunk/prismatic/wrist: model {self.model!r} has "
                f"trunk={cfg.trunk}, prismatic={cfg.prismatic}, wrist={cfg.wrist}"
            )
        return self

    def _check_modules(self) -> RobotConfig:
        """A module list says everything: nothing else may be set next to it; a mobile
        robot is refused until the plant runs a floating base."""
        others = sorted(self.model_fields_set & {"model", "trunk", "prismatic", "wrist"})
        if others:
            raise ValueError(
                f"expected either modules or {'/'.join(others)}: the module list already "
                "says which modules the robot has"
            )
        try:
            chain = ModuleChain.parse(self.modules or [])
        except ModuleChainError as exc:
            where = "" if exc.index is None else f"[{exc.index}]: "
            raise ValueError(f"{MODULES_AT}{where}{exc.reason}") from None
        if chain.mobile:
            raise ValueError(
                f"{MODULES_AT}a mobile robot (wheeled modules first) is modelled (anat-mj model "
                "--modules ...) but the plant does not run a floating base yet: expected a "
                "fixed-base arm, prismatic? rotary{1..32} wrist?"
            )
        return self

    def configuration(self) -> Configuration:
        if self.modules is not None:
            return ModuleChain.parse(self.modules).configuration()
        if self.model is not None:
            return CHECKED_IN[self.model]
        return Configuration(trunk=self.trunk or 3, prismatic=self.prismatic, wrist=self.wrist)


#: Marks a module-list error whose item index extends the key path (``robot.modules[2]``).
MODULES_AT = "modules item "


class InitialState(BaseModel):
    """Initial joint positions [m or rad] and velocities; the ``home`` keyframe for
    joints left out."""

    model_config = _STRICT
    q: dict[str, float] = Field(default_factory=dict)
    qd: dict[str, float] = Field(default_factory=dict)


class Sensors(BaseModel):
    """Encoder model. None means the MJCF's documented default."""

    model_config = _STRICT
    noise_std: ScalarOrJoints = None
    resolution: ScalarOrJoints = None
    bias_walk_std: ScalarOrJoints = 0.0

    @field_validator("noise_std", "resolution", "bias_walk_std")
    @classmethod
    def _non_negative(cls, value: ScalarOrJoints) -> ScalarOrJoints:
        values = value.values() if isinstance(value, dict) else [value]
        if any(v is not None and v < 0 for v in values):
            raise ValueError("expected values >= 0")
        return value


class ModelError(BaseModel):
    """Relative mismatch of the nominal model against the plant (0.05 = 5 %).
    With ``random``, each body's and joint's factor is drawn uniformly in
    [1 − e, 1 + e] from the run's generator; otherwise every factor is 1 + e."""

    model_config = _STRICT
    mass: float = Field(0.05, ge=0, lt=1)
    inertia: float = Field(0.05, ge=0, lt=1)
    damping: float = Field(0.1, ge=0, lt=1)
    friction: float = Field(0.1, ge=0, lt=1)
    random: bool = True


class StageConfig(BaseModel):
    """A stage chosen by registry name or ``module:Class``, with its parameters."""

    model_config = ConfigDict(frozen=True, extra="allow", allow_inf_nan=False)
    type: str

    def params(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


class DetectorConfig(StageConfig):
    """``fdi.detector``: ``type`` defaults to the threshold detector."""

    type: str = "threshold"


class ControllerConfig(StageConfig):
    """``controller``: ``type`` defaults to PD."""

    type: str = "pd"


class BankConfig(NamedTuple):
    """One FDI bank: an observer and the detector of its residuals, with the key
    paths that name them in errors (``fdi.observer[1]``, ``fdi.detector``)."""

    observer: StageConfig
    detector: DetectorConfig
    observer_key: str
    detector_key: str


class FdiConfig(BaseModel):
    """``fdi``: one bank (an observer mapping) or several (a list of them). The
    detector mapping serves every bank, or a list gives one per bank."""

    model_config = _STRICT
    observer: StageConfig | list[StageConfig]
    detector: DetectorConfig | list[DetectorConfig] = Field(default_factory=DetectorConfig)

    def _observers(self) -> list[StageConfig]:
        return self.observer if isinstance(self.observer, list) else [self.observer]

    @model_validator(mode="after")
    def _one_detector_per_bank(self) -> FdiConfig:
        observers = self._observers()
        if not observers:
            raise ValueError("observer: expected an observer mapping or a non-empty list")
        if isinstance(self.detector, list) and len(self.detector) != len(observers):
            raise ValueError(
                f"detector: expected one detector mapping, or a list of {len(observers)} "
                f"(one per observer), got a list of {len(self.detector)}"
            )
        return self

    def banks(self) -> list[BankConfig]:
        """The banks in order, each with its own detector configuration."""
        many = isinstance(self.observer, list)
        out = []
        for i, observer in enumerate(self._observers()):
            okey = f"fdi.observer[{i}]" if many else "fdi.observer"
            if isinstance(self.detector, list):
                detector, dkey = self.detector[i], f"fdi.detector[{i}]"
            else:
                detector, dkey = self.detector, "fdi.detector"
            out.append(BankConfig(observer, detector, okey, dkey))
        return out


class SupervisorConfig(BaseModel):
    """What the supervisor does with isolation decisions (anat_mj/ftc/supervisor.py,
    docs/fault-tolerance.md). Times in seconds."""

    model_config = _STRICT
    response: Literal["auto", "none"] = "auto"
    #: Legacy switch: ``false`` is ``response: none``.
    reconfigure: bool = True
    guard_time: float = Field(0.5, gt=0)
    arbitration: float = Field(0.1, ge=0)
    stuck: Literal["refuse", "substitute"] = "refuse"

    @model_validator(mode="after")
    def _consistent(self) -> SupervisorConfig:
        if not self.reconfigure and "response" in self.model_fields_set and self.response != "none":
            raise ValueError(
                "expected either response or the legacy reconfigure: reconfigure false "
                f"means response none, got response {self.response!r}"
            )
        return self

    @property
    def effective_response(self) -> Literal["auto", "none"]:
        return "none" if not self.reconfigure else self.response


class IkConfig(BaseModel):
    """``ik``: the differential IK that solves a ``tool_path`` reference inside the loop
    (anat_mj/task/ik/, docs/task.md). ``rate`` [Hz] must divide the control rate;
    ``gain`` is the CLIK gain K_p [1/s] (``gain / rate <= 1``); ``posture`` [m or rad]
    per joint is what the redundancy is drawn to (the initial pose elsewhere);
    ``avoid_obstacles: false`` lets the IK ignore ``scene.obstacles`` (they stay in the
    plant); ``options`` go to the solver's constructor (its keyword arguments)."""

    model_config = _STRICT
    solver: Literal["pinv", "mink"] = "pinv"
    rate: float = Field(100.0, gt=0)
    gain: float = Field(50.0, gt=0)
    posture: dict[str, float] = Field(default_factory=dict)
    avoid_obstacles: bool = True
    options: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _stable_gain(self) -> IkConfig:
        if self.gain / self.rate > 1.0:
            raise ValueError(
                f"gain: expected gain / rate <= 1 (the CLIK error would overshoot), got "
                f"gain {self.gain} with rate {self.rate}"
            )
        return self


class SphereConfig(BaseModel):
    """A sphere obstacle: ``center`` [m] in the world frame, ``radius`` [m]."""

    model_config = _STRICT
    type: Literal["sphere"] = "sphere"
    center: list[float] = Field(min_length=3, max_length=3)
    radius: float = Field(gt=0)
    name: str | None = None


class BoxConfig(BaseModel):
    """A box obstacle: ``center`` [m], ``half_sizes`` [m] along its axes, ``quat``
    (w, x, y, z; axis-aligned when left out), all in the world frame."""

    model_config = _STRICT
    type: Literal["box"] = "box"
    center: list[float] = Field(min_length=3, max_length=3)
    half_sizes: list[float] = Field(min_length=3, max_length=3)
    quat: list[float] | None = Field(None, min_length=4, max_length=4)
    name: str | None = None


ObstacleConfig = Annotated[SphereConfig | BoxConfig, Field(discriminator="type")]


class SceneConfig(BaseModel):
    """``scene``: static obstacles, added as collision geoms to the plant's model and the
    nominal model (anat_mj/task/obstacles.py)."""

    model_config = _STRICT
    obstacles: list[ObstacleConfig] = Field(default_factory=list)

    def built(self) -> list[Any]:
        """The obstacles as :mod:`anat_mj.task.obstacles` values (validated there)."""
        from anat_mj.task.obstacles import Box, Sphere

        kinds = {"sphere": Sphere, "box": Box}
        return [kinds[o.type](**o.model_dump(exclude={"type"})) for o in self.obstacles]


class Output(BaseModel):
    model_config = _STRICT
    rerun: bool = True
    body_rate_hz: float = Field(50.0, gt=0)
    settling_time: float = Field(2.0, ge=0)
    #: ``anat-mj run`` also runs response: none and the fault-free run (same seed).
    baseline: bool = False
    #: The error band [m or rad] per joint the recovery figures judge against (the
    #: fault-free run's on the same seed, as ``anat-mj bench`` passes it); None: the
    #: run's own pre-fault band (docs/metrics.md, "Fault tolerance").
    recovery_band: dict[str, Annotated[float, Field(ge=0, allow_inf_nan=False)]] | None = None
    #: Start [s] of the fault-free peak score's window (default: the detector's
    #: startup); the benchmark sets a fault-free run's drawn onset (record/scores.py).
    score_from: float | None = Field(None, ge=0, allow_inf_nan=False)


class Scenario(BaseModel):
    """A validated scenario. Times in seconds."""

    model_config = _STRICT
    name: str = Field(min_length=1)
    description: str = ""
    robot: RobotConfig = Field(default_factory=lambda: RobotConfig(model="anat5"))
    duration: float = Field(gt=0)
    timestep: float = Field(0.001, gt=0, le=0.01)
    control_period: float | None = Field(None, gt=0)
    seed: int = Field(0, ge=0)
    initial: InitialState = Field(default_factory=InitialState)
    reference: Reference = Field(default_factory=Hold)
    sensors: Sensors = Field(default_factory=Sensors)
    model_error: ModelError = Field(default_factory=ModelError)
    faults: list[FaultSpec] = Field(default_factory=list)
    fdi: FdiConfig | None = None
    controller: ControllerConfig = Field(default_factory=ControllerConfig)
    supervisor: SupervisorConfig = Field(default_factory=SupervisorConfig)
    ik: IkConfig = Field(default_factory=IkConfig)
    scene: SceneConfig = Field(default_factory=SceneConfig)
    output: Output = Field(default_factory=Output)

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        period = self.control_period or self.timestep
        return round(period / self.timestep)

    @property
    def steps(self) -> int:
        """Control ticks in the run."""
        return round(self.duration / (self.timestep * self.substeps))

    def resolved_fault_ids(self) -> list[str]:
        """Each fault's id: its own, or ``f<i>_`` + :func:`anat_mj.faults.resolved_id`
        (``f0_sensor_bias_q3``; ``tool`` for a payload, which has no joint)."""
        return [f.id or f"f{i}_{resolved_id(f)}" for i, f in enumerate(self.faults)]


def format_key_path(loc: tuple[int | str, ...]) -> str:
    """``faults[1].onset`` from its parts (pydantic's or a key path's); else ``(top level)``."""
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path += f".{part}" if path else str(part)
    return path or "(top level)"


def _item_in_message(loc: tuple[Any, ...], message: str) -> tuple[tuple[Any, ...], str]:
    """A module-list error names its item (``modules item [2]: ...``): move the index
    into the key path, ``robot.modules[2]``."""
    match = re.match(rf"{MODULES_AT}(?:\[(\d+)\]: )?(.*)", message, re.S)
    if match is None:
        return loc, message
    index = () if match[1] is None else (int(match[1]),)
    return (*loc, "modules", *index), match[2]


def _format_pydantic(source: str, err: ValidationError) -> ScenarioError:
    lines = []
    for e in err.errors(include_url=False):
        # Discriminated unions add the tag to the path (reference.sine.amplitude):
        # drop it so the path is the file's own key path.
        loc = tuple(p for p in e["loc"] if p not in _UNION_TAGS)
        given = e.get("input")
        given_text = "" if e["type"] == "missing" else f" (got {quote(given)})"
        message = e["msg"].removeprefix("Value error, ")
        loc, message = _item_in_message(loc, message)
        if e["type"] == "extra_forbidden" and loc and isinstance(loc[-1], str):
            message += did_you_mean(loc[-1], keys_at(Scenario, e["loc"][:-1]))
        lines.append(f"{source}: {format_key_path(loc)}: {message}{given_text}")
    return ScenarioError("\n".join(lines))


#: Tags that unions add to an error's location: each tagged member's ``type``, and the
#: member names of the stage unions.
_UNION_TAGS = {
    model.model_fields["type"].default
    for model in (Hold, Step, Sine, MultiSine, Quintic, ToolPathReference, SphereConfig, BoxConfig)
} | {tag for name in ("StageConfig", "DetectorConfig") for tag in (name, f"list[{name}]")}
_UNION_TAGS |= TRIGGER_TAGS


def _bools_for_numbers(source: str, data: dict[str, Any]) -> None:
    """Refuse a boolean where a number goes: lax validation reads ``true`` as 1 (and
    YAML reads yes/no/on/off as booleans). A strict pass finds them, and only them:
    it would also refuse numbers written as strings (``1e-3`` is one in YAML)."""
    try:
        Scenario.model_validate(data, strict=True)
    except ValidationError as err:
        lines = []
        for e in err.errors(include_url=False):
            if e["type"] not in ("float_type", "int_type") or not isinstance(e["input"], bool):
                continue
            # Drop tags of unions (``reference.sine``, ``sensors.noise_std.float``).
            loc = tuple(p for p in e["loc"] if p not in _UNION_TAGS | {"float", "int"})
            lines.append(f"{source}: {format_key_path(loc)}: expected a number, got {e['input']!r}")
        if lines:
            raise ScenarioError("\n".join(dict.fromkeys(lines))) from None


def parse_schema(
    data: dict[str, Any],
    source: str = "<scenario>",
    base_dir: Path | None = None,
    checks: Checks | None = None,
) -> Scenario:
    """The first pass of a scenario's validation: the schema (types, ranges, unknown
    keys), numbers given as booleans, and the run size; raise ScenarioError.

    The checks against the robot and the calibration files' fingerprints follow in
    :func:`anat_mj.loop.validate.parse_scenario`, which is what loads a scenario.

    Args:
        data: The scenario mapping (not modified).
        source: Named in error messages (the file, or a sweep run).
        base_dir: Directory that relative file names in the scenario (a detector's
            calibration) are relative to; None leaves them as given.
        checks: Run-size limit (anat_mj.config.limits.Checks); None for the defaults.
    """
    checks = Checks() if checks is None else checks
    if base_dir is not None:
        data = copy.deepcopy(data)
        resolve_relative_files(data, Path(base_dir))
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as err:
        raise _format_pydantic(source, err) from None
    _bools_for_numbers(source, data)
    check_run_size(scenario, source, checks)  # before anything sized by the run
    return scenario


def resolve_relative_files(data: dict[str, Any], base: Path) -> None:
    """Files a scenario names (a detector's calibration) are relative to the scenario,
    and a ``module:Class`` stage's module is looked for next to it first."""
    if _names_a_plugin(data):
        add_scenario_dir(base)
    fdi = data.get("fdi")
    observers = fdi.get("observer") if isinstance(fdi, dict) else None
    for observer in observers if isinstance(observers, list) else [observers]:
        # a learned observer's weights file (anat_mj/observers/learned.py)
        model = observer.get("model") if isinstance(observer, dict) else None
        if isinstance(model, str) and not Path(model).is_absolute():
            observer["model"] = str(base / model)
    detectors = fdi.get("detector") if isinstance(fdi, dict) else None
    for detector in detectors if isinstance(detectors, list) else [detectors]:
        if isinstance(detector, dict) and isinstance(detector.get("calibration"), str):
            calibration = Path(detector["calibration"])
            if not calibration.is_absolute():
                detector["calibration"] = str(base / calibration)


def _names_a_plugin(node: Any) -> bool:
    """Whether a ``type: module:Class`` appears anywhere in the mapping."""
    if isinstance(node, dict):
        kind = node.get("type")
        return (isinstance(kind, str) and ":" in kind) or any(
            _names_a_plugin(v) for v in node.values()
        )
    return isinstance(node, list) and any(_names_a_plugin(v) for v in node)
