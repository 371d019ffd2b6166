"""The one construction path of a run: the true model, the nominal model, the faults,
the plant and the stages, built from a validated scenario and a seed.

:func:`build_run` is what the runner steps; :func:`check_against_robot` (called by
:func:`anat_mj.loop.validate.parse_scenario`) builds the same pieces with the same
functions to check a scenario against its robot before anything runs or is written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from anat_mj.errors import AnatError, FaultDefinitionError, ScenarioError
from anat_mj.faults import FaultSpec
from anat_mj.loop.reference import bind_reference, check_limits
from anat_mj.loop.registry import Stages, instantiate_stages
from anat_mj.loop.triggers import check_triggers
from anat_mj.model import build
from anat_mj.model.model_error import apply_model_error
from anat_mj.model.nominal import NominalModel
from anat_mj.plant.encoders import EncoderConfig
from anat_mj.plant.plant import Plant
from anat_mj.stages import ReferenceSample

if TYPE_CHECKING:
    from anat_mj.config.scenario import Scenario, StageConfig

__all__ = [
    "BuiltRun",
    "build_plant",
    "build_run",
    "build_task",
    "check_against_robot",
    "check_task",
    "encoder_config",
    "initial_position",
    "initial_velocity",
    "is_task_space",
    "nominal_model",
    "obstacle_names",
    "resolved_faults",
    "true_model",
]


@dataclass(frozen=True)
class BuiltRun:
    """The pieces of one run, as :func:`build_run` returns them.

    Attributes:
        model: The plant's (true) MjModel; only the plant, the recorder and the metrics
            may read it.
        nominal: The stages' model (with the scenario's mismatch).
        joints: Joint names, in model order.
        faults: The scenario's faults with their ids filled in.
        stages: The observers, detectors and controller, built but not reset.
        encoder: The encoder model the plant applies.
        plant: The plant, not yet reset.
        period: Control period [s].
    """

    model: mujoco.MjModel
    nominal: NominalModel
    joints: tuple[str, ...]
    faults: list[FaultSpec]
    stages: Stages
    encoder: EncoderConfig
    plant: Plant
    period: float


def true_model(scenario: Scenario) -> mujoco.MjModel:
    """The robot the scenario names, assembled from its modules, with the scene's
    obstacles as collision geoms (``obstacle_<name>``; anat_mj/task/obstacles.py)."""
    cfg = scenario.robot.configuration()
    if not scenario.scene.obstacles:
        return build(cfg.trunk, cfg.prismatic, cfg.wrist)
    from anat_mj.model.assemble import build_spec
    from anat_mj.task.obstacles import add_to_spec

    spec = build_spec(cfg.trunk, cfg.prismatic, cfg.wrist)
    add_to_spec(spec, scenario.scene.built())
    return spec.compile()


def obstacle_names(scenario: Scenario) -> tuple[str, ...]:
    """The obstacle geoms' names in the models :func:`true_model` builds."""
    if not scenario.scene.obstacles:
        return ()
    from anat_mj.task.obstacles import geom_names

    return geom_names(scenario.scene.built())


def is_task_space(scenario: Scenario) -> bool:
    """Whether the reference is a ``tool_path`` (solved by the IK in the loop)."""
    return scenario.reference.type == "tool_path"


def build_task(scenario: Scenario, nominal: NominalModel, q0: np.ndarray) -> Any:
    """The IK-solved trajectory of a ``tool_path`` scenario
    (:class:`anat_mj.loop.task_reference.TaskTrajectory`), on the nominal model; the
    IK keeps clear of the scene's obstacles unless ``ik.avoid_obstacles`` is false."""
    from anat_mj.loop.task_reference import task_trajectory

    names = obstacle_names(scenario) if scenario.ik.avoid_obstacles else ()
    return task_trajectory(scenario, nominal, q0, names)


def build_plant(
    scenario: Scenario,
    model: mujoco.MjModel,
    faults: list[FaultSpec],
    rng: np.random.Generator,
    encoder: EncoderConfig | None = None,
) -> Plant:
    """The plant on ``model`` with the scenario's faults and encoder model."""
    if encoder is None:
        encoder = encoder_config(scenario, tuple(model.joint(i).name for i in range(model.njnt)))
    return Plant(model, faults, encoder=encoder, rng=rng, substeps=scenario.substeps)


def build_run(scenario: Scenario, seed: int) -> BuiltRun:
    """Build one run. One ``SeedSequence(seed)`` is spawned into the plant's stream and
    the model-error stream; the stages get no randomness."""
    plant_seed, model_seed = np.random.SeedSequence(seed).spawn(2)
    model = true_model(scenario)
    nominal = nominal_model(scenario, np.random.default_rng(model_seed))
    joints = nominal.joint_names
    faults = resolved_faults(scenario)
    stages = instantiate_stages(scenario, scenario.name, nominal)
    encoder = encoder_config(scenario, joints)
    plant = build_plant(scenario, model, faults, np.random.default_rng(plant_seed), encoder)
    period = scenario.timestep * scenario.substeps
    return BuiltRun(model, nominal, joints, faults, stages, encoder, plant, period)


def encoder_config(scenario: Scenario, joints: tuple[str, ...]) -> EncoderConfig:
    """The scenario's ``sensors`` block as the plant's encoder model; a per-joint mapping
    becomes an (n,) array in ``joints`` order (a joint it leaves out: the MJCF value)."""

    def vector(value: Any) -> Any:
        if not isinstance(value, dict):
            return value
        return np.array([value.get(j, np.nan) for j in joints])

    s = scenario.sensors
    walk = vector(s.bias_walk_std)
    return EncoderConfig(
        noise_std=vector(s.noise_std),
        resolution=vector(s.resolution),
        bias_walk_std=np.nan_to_num(walk) if isinstance(walk, np.ndarray) else walk,
    )


def nominal_model(scenario: Scenario, rng: np.random.Generator) -> NominalModel:
    """The controller's model: the robot with the scenario's mismatch drawn from ``rng``
    (``model_error``), evaluated once per control period."""
    error = scenario.model_error.model_dump()  # mass, inertia, damping, friction, random
    mismatched = apply_model_error(true_model(scenario), rng=rng, **error)
    return NominalModel(mismatched, scenario.timestep * scenario.substeps)


def _joint_error(source: str, key: str, names: set[str], joints: tuple[str, ...]) -> None:
    unknown = sorted(names - set(joints))
    if unknown:
        raise ScenarioError(
            f"{source}: {key}: unknown joint(s) {unknown}; the robot has {list(joints)}"
        )


def check_against_robot(scenario: Scenario, source: str) -> None:
    """The checks that need the robot: joints, limits, timing, stages."""
    model = true_model(scenario)
    period = scenario.control_period or scenario.timestep
    if not math.isclose(scenario.substeps * scenario.timestep, period, rel_tol=1e-9):
        raise ScenarioError(
            f"{source}: control_period: expected a whole multiple of timestep "
            f"{scenario.timestep}, got {period}"
        )
    nominal = nominal_model(scenario, np.random.default_rng(0))
    joints = nominal.joint_names
    _joint_error(source, "initial.q", set(scenario.initial.q), joints)
    _joint_error(source, "initial.qd", set(scenario.initial.qd), joints)
    for key in ("noise_std", "resolution", "bias_walk_std"):
        value = getattr(scenario.sensors, key)
        if isinstance(value, dict):
            _joint_error(source, f"sensors.{key}", set(value), joints)
    for key, values in (("q", scenario.initial.q), ("qd", scenario.initial.qd)):
        for name, value in values.items():
            if not abs(value) < mujoco.mjMAXVAL:  # MuJoCo's own divergence bound
                raise ScenarioError(
                    f"{source}: initial.{key}.{name}: expected |value| < {mujoco.mjMAXVAL:g} "
                    f"(MuJoCo treats larger states as diverged), got {value!r}"
                )
    q0 = initial_position(scenario, model)
    for i, name in enumerate(joints):
        lo, hi = nominal.q_range[i]
        if not lo - 1e-9 <= q0[i] <= hi + 1e-9:
            raise ScenarioError(
                f"{source}: initial.q.{name}: {float(q0[i])!r} is outside the joint limits "
                f"[{lo}, {hi}]"
            )
    _joint_error(source, "reference", scenario.reference.joints(), joints)
    band = scenario.output.recovery_band
    if band is not None:
        _joint_error(source, "output.recovery_band", set(band), joints)
        if set(band) != set(joints):
            raise ScenarioError(
                f"{source}: output.recovery_band: expected a band for every joint "
                f"{list(joints)}, got {sorted(band)}"
            )
    if is_task_space(scenario):
        check_task(scenario, source, nominal, q0)
    elif "ik" in scenario.model_fields_set:
        raise ScenarioError(
            f"{source}: ik: expected only with reference.type tool_path (the IK solves a "
            f"tool path), got reference.type {scenario.reference.type!r}"
        )
    else:
        trajectory = bind_reference(scenario.reference, joints, q0)
        try:
            check_limits(trajectory, nominal.q_range, joints)
        except ValueError as exc:
            raise ScenarioError(f"{source}: reference: {exc}") from None
    ids = scenario.resolved_fault_ids()
    for i, fault in enumerate(scenario.faults):
        if fault.onset is not None and fault.onset >= scenario.duration:
            raise ScenarioError(
                f"{source}: faults[{i}].onset: {fault.onset} s is not before the duration "
                f"{scenario.duration} s"
            )
    if len(set(ids)) != len(ids):
        raise ScenarioError(f"{source}: faults: fault ids must be unique, got {ids}")
    check_triggers(scenario, source, joints)
    try:
        build_plant(scenario, model, resolved_faults(scenario), np.random.default_rng(0))
    except FaultDefinitionError as exc:
        index = ids.index(exc.fault_id) if getattr(exc, "fault_id", None) in ids else None
        where = f"faults[{index}].{exc.field}" if index is not None else "faults"
        raise ScenarioError(f"{source}: {where}: {exc}") from None
    check_stages(scenario, source, nominal, q0)


def check_task(scenario: Scenario, source: str, nominal: NominalModel, q0: np.ndarray) -> None:
    """The ``tool_path`` reference, ``ik`` and ``scene`` against the robot: the path's
    values, the IK rate against the control rate, the posture's joints, the solver's
    options (it is built once), and one solve at t = 0.

    Raises:
        ScenarioError: Naming ``source`` and the key (``reference.waypoints``,
            ``ik.rate``, ``ik.options``, ``scene.obstacles``).
    """
    from anat_mj.loop.task_reference import tool_path
    from anat_mj.task.errors import TaskDefinitionError

    period = scenario.timestep * scenario.substeps
    ticks = 1.0 / (scenario.ik.rate * period)
    if abs(ticks - round(ticks)) > 1e-9 * max(1.0, ticks) or round(ticks) < 1:
        raise ScenarioError(
            f"{source}: ik.rate: expected a rate that divides the control rate "
            f"{1.0 / period:g} Hz (a whole number of control ticks per solve), got "
            f"{scenario.ik.rate:g} Hz"
        )
    _joint_error(source, "ik.posture", set(scenario.ik.posture), nominal.joint_names)
    key = "scene.obstacles"
    try:
        obstacle_names(scenario)
        key = "reference"
        tool_path(scenario)
        key = "ik"
        task = build_task(scenario, nominal, q0)
    except TaskDefinitionError as exc:
        raise ScenarioError(f"{source}: {key}: {exc}") from None
    except TypeError as exc:  # only the solver, given ik.options it does not take
        raise ScenarioError(
            f"{source}: ik.options: expected keyword arguments of the {scenario.ik.solver!r} "
            f"solver (anat_mj/task/ik/), got {sorted(scenario.ik.options)}: {exc}"
        ) from None
    task.sample(0.0, ReferenceSample(*np.zeros((3, nominal.n))))


def check_stages(scenario: Scenario, source: str, nominal: NominalModel, q0: np.ndarray) -> None:
    """Build the stages as a run does, and reset each built-in one once: the checks a
    stage can only make against the robot (a gain per joint) or a file (the detector's
    calibration against the observer's residual names) then fail here, before anything
    runs or is written. A user's ``module:Class`` stage is built but not reset: its
    reset may do anything, and is its run's business.

    Raises:
        ScenarioError: Naming ``source`` and the stage's key (``fdi.observer``).
    """
    stages = instantiate_stages(scenario, source, nominal)
    key, config = "controller", scenario.controller
    try:
        if _builtin(config):
            stages.controller.reset(nominal)
        banks = scenario.fdi.banks() if scenario.fdi is not None else []
        names: dict[str, str] = {}
        for cfg, bank in zip(banks, stages.banks, strict=True):
            if not _builtin(cfg.observer):
                continue
            key, config = cfg.observer_key, cfg.observer
            spec = bank.observer.reset(nominal, q0.copy(), np.zeros(nominal.n))
            for name in spec.names:
                if name in names:
                    raise ScenarioError(
                        f"residual {name!r} is also a residual of {names[name]}: expected "
                        "banks with distinct residual names (another observer or scheme)"
                    )
                names[name] = cfg.observer_key
            if _builtin(cfg.detector):
                key, config = cfg.detector_key, cfg.detector
                bank.detector.reset(nominal, spec)
        key = "controller"
        check_fhat_source(scenario, stages)
    except AnatError as exc:
        raise ScenarioError(f"{source}: {key}: {exc}") from None
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{source}: {key}: bad parameters for {config.type!r}: {exc}") from None


def check_fhat_source(scenario: Scenario, stages: Stages) -> None:
    """A controller's ``fhat_source`` must name one of the scenario's banks."""
    source = getattr(stages.controller, "fhat_source", None)
    if source is None:
        return
    types = [cfg.observer.type for cfg in scenario.fdi.banks()] if scenario.fdi else []
    if source not in types:
        raise ScenarioError(
            f"fhat_source: expected the type of one of the fdi banks {types}, got {source!r}"
        )


def _builtin(*configs: StageConfig) -> bool:
    """Whether every one of these stages is a registry name (not ``module:Class``)."""
    return not any(":" in c.type for c in configs)


def resolved_faults(scenario: Scenario) -> list[FaultSpec]:
    """The scenario's faults with their ids filled in."""
    return [
        f.model_copy(update={"id": fid})
        for f, fid in zip(scenario.faults, scenario.resolved_fault_ids(), strict=True)
    ]


def initial_position(scenario: Scenario, model: mujoco.MjModel) -> np.ndarray:
    """q(0): the ``home`` keyframe, overridden per joint by ``initial.q``."""
    q0 = model.key("home").qpos.copy()
    for name, value in scenario.initial.q.items():
        q0[model.joint(name).id] = value
    return q0


def initial_velocity(scenario: Scenario, model: mujoco.MjModel) -> np.ndarray:
    qd0 = np.zeros(model.nv)
    for name, value in scenario.initial.qd.items():
        qd0[model.joint(name).id] = value
    return qd0
