"""The closed loop: one scenario → one run.

Order of a control tick (DESIGN.md): plant → observer → detector → supervisor →
controller. The plant object stays in this module: stages receive only y, the
commanded torque, the reference and the nominal model (anat_mj.loop.stages).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from anat_mj.config.scenario import Scenario
from anat_mj.errors import ScenarioError, SimulationDivergedError
from anat_mj.ftc.jump_hold import JumpHold
from anat_mj.ftc.supervisor import BankInfo, Supervisor
from anat_mj.loop.build import (
    build_run,
    build_task,
    initial_position,
    initial_velocity,
    is_task_space,
    obstacle_names,
)
from anat_mj.loop.reference import bind_reference
from anat_mj.loop.registry import Stages
from anat_mj.loop.stages import (
    ControlInput,
    Decision,
    ObserverOutput,
    ReferenceSample,
    ResidualSpec,
)
from anat_mj.plant.encoders import EncoderConfig, encoder_arrays
from anat_mj.plant.layout import ModelLayout
from anat_mj.record.columns import ColumnRecorder
from anat_mj.record.files import write_run_directory
from anat_mj.record.metrics import run_metrics

#: Cut-off of the velocity filter used when no observer provides q̂̇ [Hz].
VELOCITY_FILTER_HZ = 20.0


@dataclass
class RunResult:
    """A finished (or diverged) run.

    Attributes:
        status: ``"ok"`` or ``"diverged"``.
        columns: The timeseries columns (contract names), one row per tick.
        summary: The summary.json mapping.
        model: The plant's MjModel as built (geometry for the recorder).
        run_dir: Where the files were written, if they were.
    """

    status: str
    columns: dict[str, np.ndarray]
    summary: dict[str, Any]
    model: mujoco.MjModel
    run_dir: Path | None = None
    events: list[dict[str, Any]] = field(default_factory=list)


class VelocityFilter:
    """First-order filtered difference of y, for runs without an observer."""

    def __init__(self, y0: np.ndarray, dt: float, cutoff_hz: float = VELOCITY_FILTER_HZ):
        self.a = math.exp(-2 * math.pi * cutoff_hz * dt)
        self.dt = dt
        self.prev = y0.copy()
        self.v = np.zeros_like(y0)

    def update(self, y: np.ndarray) -> np.ndarray:
        self.v *= self.a
        self.v += (1 - self.a) / self.dt * (y - self.prev)
        self.prev[:] = y
        return self.v


class _Loop:
    """The per-tick state of one run (kept out of the stages' reach)."""

    def __init__(self, scenario: Scenario, seed: int) -> None:
        self.scenario = scenario
        built = build_run(scenario, seed)
        self.model, self.nominal, self.plant = built.model, built.nominal, built.plant
        self.joints, self.faults = built.joints, built.faults
        self.stages: Stages = built.stages
        self.banks = self.stages.banks
        period, encoder = built.period, built.encoder
        sup = scenario.supervisor
        self.supervisor = Supervisor(
            self.joints,
            period,
            _noise_floor(encoder, self.nominal.model),
            response=sup.effective_response,
            guard_time=sup.guard_time,
            arbitration=sup.arbitration,
            stuck=sup.stuck,
        )
        self.period = period
        n = self.nominal.n
        self.ref = ReferenceSample(np.zeros(n), np.zeros(n), np.zeros(n))
        self.zeros = np.zeros(n)
        self.tau = np.zeros(n)
        self.q_feedback = np.zeros(n)
        self.y_corrected = np.zeros(n)
        self._comp = np.zeros(n)
        self.status: str = "ok"
        self.diverged_at: float | None = None
        self.message: str | None = None

    def start(self) -> np.ndarray:
        s = self.scenario
        q0, qd0 = initial_position(s, self.model), initial_velocity(s, self.model)
        y = self.plant.reset(q0, qd0).copy()
        self.task = None
        if is_task_space(s):
            # the IK starts from the controller's estimate (the first reading), and a
            # total actuator failure is answered by the brake (docs/task.md)
            self.task = build_task(s, self.nominal, y)
            self.trajectory = self.task
            self._tool_site = self.model.site("tool").id
            self._tool = np.zeros((s.steps, 3))
            self._obstacle_geoms = {self.model.geom(g).id for g in obstacle_names(s)}
            self.obstacle_contact_ticks = 0
            self.brake_log: list[dict[str, Any]] = []
        else:
            self.trajectory = bind_reference(s.reference, self.joints, q0)
        controller = self.stages.controller
        controller.reset(self.nominal)
        infos, names, self._slices = [], [], []
        self.specs: list[ResidualSpec] = []
        for bank in self.banks:
            spec = bank.observer.reset(self.nominal, y, self.zeros)
            if not isinstance(spec, ResidualSpec):
                raise ScenarioError(
                    f"{s.name}: {_bank_label(bank)}: Observer.reset must return a "
                    f"ResidualSpec (names, signature, isolates), got {type(spec).__name__}"
                )
            bank.detector.reset(self.nominal, spec)
            self.specs.append(spec)
            self._slices.append(slice(len(names), len(names) + spec.size))
            names.extend(spec.names)
            infos.append(BankInfo(_bank_label(bank), spec.isolates, spec.signature))
        self.fhat_bank = _fhat_bank(
            self.banks, self.specs, getattr(controller, "fhat_source", None)
        )
        self.supervisor.reset(infos, self._remap_sensor, _accommodation_text(self))
        sensor_bank = any(spec.isolates == "sensor" for spec in self.specs)
        self.hold = (
            JumpHold(
                self.joints,
                self.period,
                self.supervisor.noise_floor,
                nominal=self.nominal,
                torque=self.tau,
                braked=self.supervisor.braked,
            )
            if sensor_bank and self.supervisor.response == "auto"
            else None
        )
        if self.hold is not None:
            self._correction = (self.supervisor.offset, self.supervisor.gain)  # edited in place
            self.supervisor.held = self.hold.held  # one array: the supervisor reads the holds
        if self.task is not None:
            self.supervisor.enable_brakes(_fhat_lag(self.banks, self.fhat_bank))
        self.velocity = VelocityFilter(y, self.period)
        # the per-tick outputs: one slot per bank, or without banks the corrected
        # reading and the filtered velocity (arrays updated in place)
        none_out = ObserverOutput(self.y_corrected, self.velocity.v, self.zeros, np.zeros(0))
        self._outs: list[ObserverOutput] = [none_out] * max(1, len(self.banks))
        self._decisions: list[Decision | None] = [None] * len(self.banks)
        self.control_input = ControlInput(
            t=0.0,
            q=self.q_feedback,
            qd=self.zeros,
            fhat=self.zeros,
            reference=self.ref,
            sensor_ok=self.supervisor.sensor_ok,
            accommodate=self.supervisor.accommodate,
        )
        # Residual names are known once the observers have seen the model (reset).
        self.recorder = ColumnRecorder(
            s.steps, self.joints, names, [str(f.id) for f in self.faults]
        )
        self.residual_names = tuple(names)
        self.alarm_events: list[dict[str, Any]] = []
        self._alarm_prev = [np.zeros(sl.stop - sl.start, bool) for sl in self._slices]
        self._alarm_key = [a.tobytes() for a in self._alarm_prev]
        self._loop_compensates = controller.fault_compensation == "loop"
        return y

    def residual_rows(self) -> dict[str, dict[str, Any]]:
        """Each residual's bank target and signature row (the joints it fires for)."""
        rows: dict[str, dict[str, Any]] = {}
        for spec in self.specs:
            for k, name in enumerate(spec.names):
                joints = [j for j, on in zip(self.joints, spec.signature[k], strict=True) if on]
                rows[name] = {"isolates": spec.isolates, "joints": joints}
        return rows

    def _remap_sensor(self, joint: int, scale: float, shift: float, velocity: float | None) -> None:
        for bank in self.banks:
            bank.observer.remap_sensor(joint, scale, shift, velocity)
        self.velocity.prev[joint] = scale * self.velocity.prev[joint] + shift
        self.velocity.v[joint] *= scale

    def observe(
        self, t: float, y: np.ndarray
    ) -> tuple[list[ObserverOutput], list[Decision | None]]:
        y = self.supervisor.correct(y, self.y_corrected)
        outs, decisions = self._outs, self._decisions  # filled in place every tick
        if not self.banks:
            self.velocity.update(y)  # its velocity is the output's qdhat (one object)
            return outs, decisions
        for b, bank in enumerate(self.banks):
            outs[b] = out = bank.observer.update(t, y, self.tau)
            decisions[b] = bank.detector.update(t, out)
        return outs, decisions

    def tick(self, k: int, t: float, y: np.ndarray) -> None:
        outs, decisions = self.observe(t, y)
        self.act(k, t, y, outs, decisions)

    def act(
        self,
        k: int,
        t: float,
        y: np.ndarray,
        outs: list[ObserverOutput],
        decisions: list[Decision | None],
    ) -> None:
        """The tick after the observers and detectors (a batch observes every world
        first): :meth:`decide`, the controller, :meth:`actuate`."""
        u = self.decide(t, y, outs, decisions)
        self.actuate(k, t, y, self.stages.controller.compute(u), outs, decisions)

    def decide(
        self,
        t: float,
        y: np.ndarray,
        outs: list[ObserverOutput],
        decisions: list[Decision | None],
        feedback: bool = True,
    ) -> ControlInput:
        """Reference, position feedback, the supervisor and the hold: the controller's
        input at t [s] (one object for the run, updated in place). ``feedback=False``:
        :attr:`q_feedback` already holds the corrected reading where the sensor is
        believed and the primary estimate elsewhere (a batch selects it for all its
        worlds at once)."""
        primary = outs[0]
        sup = self.supervisor
        self.trajectory.sample(t, self.ref)
        if feedback:
            np.copyto(self.q_feedback, primary.qhat)
            np.copyto(self.q_feedback, self.y_corrected, where=sup.sensor_ok)
        if sup.brakes:
            sup.observe_actuation(self.tau, outs[self.fhat_bank].fhat, self.ref.q, self.q_feedback)
        if decisions:
            corrections = sup.corrections
            sup.update(t, decisions, self.ref.q, self.q_feedback)
            if sup.corrections != corrections:  # a correction changed at this tick
                sup.apply(y, self.y_corrected)
                np.copyto(self.q_feedback, self.y_corrected, where=sup.sensor_ok)
            if sup.brake_requests:
                self._brake(t)
        fhat = outs[self.fhat_bank].fhat
        qd = primary.qdhat
        if self.hold is not None:
            qd = self.hold.update(
                t,
                self.y_corrected,
                self.q_feedback,
                qd,
                sup.sensor_ok,
                self._correction,
                sup.events,
                sup.raw_believed,
            )
        u = self.control_input  # one object for the run: the per-tick path allocates nothing
        u.t, u.qd, u.fhat = t, qd, fhat
        return u

    def actuate(
        self,
        k: int,
        t: float,
        y: np.ndarray,
        tau: np.ndarray,
        outs: list[ObserverOutput],
        decisions: list[Decision | None],
    ) -> None:
        """The controller's torque through the loop's compensation and the torque
        limits into :attr:`tau` (applied by :meth:`step`), and tick k's record."""
        self.limit(tau, outs)
        self._record(k, t, y, outs[0], outs, decisions)

    def limit(self, tau: np.ndarray, outs: list[ObserverOutput]) -> None:
        """The controller's torque through the loop's compensation and the torque
        limits into :attr:`tau`."""
        sup = self.supervisor
        fhat = outs[self.fhat_bank].fhat
        if self._loop_compensates and sup.any_accommodation:
            np.multiply(fhat, sup.accommodate, out=self._comp)
            np.subtract(tau, self._comp, out=self.tau)
            tau = self.tau
        limit = self.nominal.torque_limit
        np.minimum(tau, limit, out=self.tau)
        np.maximum(self.tau, -limit, out=self.tau)

    def step(self, k: int) -> np.ndarray | None:
        """Apply tick k's torque over one period: the next readings, or None once the
        plant diverged (the run's status and message are then set)."""
        try:
            y = self.plant.step(self.tau)
        except SimulationDivergedError as exc:
            self.diverged(k, exc)
            return None
        self.recorder.joint["tau_act"][k] = self.plant.truth.tau_act
        return y

    def diverged(self, k: int, exc: SimulationDivergedError) -> None:
        """Tick k's step diverged: the run's status, message and time, and a NaN force."""
        self.status, self.message = "diverged", str(exc)
        self.diverged_at = getattr(exc, "time", None) or self.plant.time
        self.recorder.joint["tau_act"][k] = np.nan

    def finish(self, seed: int, wall: float) -> RunResult:
        """The run's result from what was recorded (after the last :meth:`step`)."""
        columns = self.recorder.columns()
        if self.task is not None:
            _task_columns(self, columns)
        summary = _summary(self, seed, columns, wall)
        return RunResult(
            status=self.status,
            columns=columns,
            summary=summary,
            model=self.model,
            events=self.supervisor.events,
        )

    def _brake(self, t: float) -> None:
        """Pass the supervisor's brake commands to the plant, and freeze each braked
        joint in the IK at its position feedback (what the controller knows of it)."""
        for j in self.supervisor.brake_requests:
            held = self.plant.brake(j)
            if self.task is not None:
                self.task.freeze(j, float(self.q_feedback[j]))
            self.brake_log.append(
                {
                    "time": t,
                    "joint": self.joints[j],
                    "held": held,
                    "feedback": float(self.q_feedback[j]),
                }
            )
        self.supervisor.brake_requests.clear()

    def _record(
        self,
        k: int,
        t: float,
        y: np.ndarray,
        primary: ObserverOutput,
        outs: list[ObserverOutput],
        decisions: list[Decision | None],
    ) -> None:
        rec, truth = self.recorder, self.plant.truth
        rec.t[k] = t
        block = rec.joint
        block["q"][k] = truth.q
        block["qd"][k] = truth.qd
        block["y"][k] = y
        block["qref"][k] = self.ref.q
        block["qhat"][k] = self.q_feedback
        block["tau_cmd"][k] = self.tau
        block["fhat"][k] = outs[self.fhat_bank].fhat
        rec.fault[k] = truth.beta
        if self.task is not None:
            data = self.plant.data
            self._tool[k] = data.site_xpos[self._tool_site]
            if self._obstacle_geoms and data.ncon:
                geoms = self._obstacle_geoms
                con = data.contact
                if any(g in geoms for g in (*con.geom1, *con.geom2)):
                    self.obstacle_contact_ticks += 1
        for b, decision in enumerate(decisions):
            if decision is None:
                continue
            sl = self._slices[b]
            rec.residual[k, sl] = outs[b].residuals
            rec.threshold[k, sl] = self.banks[b].detector.thresholds
            alarms = decision.alarms
            rec.alarm[k, sl] = alarms
            # the alarm pattern rarely changes: comparing its bytes costs a twentieth of
            # an array reduction, which is worth it on the per-tick path
            key = alarms.tobytes()
            if key != self._alarm_key[b]:
                prev = self._alarm_prev[b]
                rising = alarms & ~prev
                if rising.any():
                    self._log_alarms(t, b, rising, decision)
                prev[:] = alarms
                self._alarm_key[b] = key
        rec.rows = k + 1

    def _log_alarms(self, t: float, bank: int, rising: np.ndarray, decision: Decision) -> None:
        names = self.specs[bank].names
        isolated = None
        if decision.isolated is not None:
            isolated = {"target": decision.isolated[0], "joint": decision.isolated[1]}
        for i in np.flatnonzero(rising):
            self.alarm_events.append({"time": t, "residual": names[i], "isolated": isolated})


def _modules(scenario: Scenario) -> dict[str, Any]:
    """The robot's module structure (summary ``modules``; ``robot`` is the name the
    scenario gave, anat5, or the structure's name when it gave modules)."""
    cfg = scenario.robot.configuration()
    return {"name": cfg.name, "trunk": cfg.trunk, "prismatic": cfg.prismatic, "wrist": cfg.wrist}


def _joint_units(model: mujoco.MjModel, joints: tuple[str, ...]) -> dict[str, str]:
    """Each joint's position unit: m for a slide (the lift), rad for a hinge."""
    slide = mujoco.mjtJoint.mjJNT_SLIDE
    return {j: "m" if model.joint(j).type[0] == slide else "rad" for j in joints}


def _noise_floor(encoder: EncoderConfig, nominal_model: mujoco.MjModel) -> np.ndarray:
    """The encoders' datasheet noise [m or rad]: the configured noise std, or the
    MJCF's, with the quantisation's own std (resolution / √12) as a floor. The
    controller may know its sensors' specifications (not their readings' truth)."""
    layout = ModelLayout.of(nominal_model)
    noise, resolution, _ = encoder_arrays(encoder, nominal_model, layout)
    return np.maximum(noise, resolution / math.sqrt(12.0))


def _bank_label(bank: Any) -> str:
    observer = bank.observer
    scheme = getattr(observer, "scheme", None)
    name = getattr(observer, "name", type(observer).__name__)
    return f"{name}.{scheme}" if scheme else str(name)


def _fhat_bank(banks: list[Any], specs: list[ResidualSpec], source: str | None) -> int:
    """The index of the bank whose f̂ the controller gets (validated in scenario)."""
    for i, bank in enumerate(banks):
        if source is not None and getattr(bank.observer, "name", None) == source:
            return i
    if source is None:
        for i, spec in enumerate(specs):
            if spec.isolates == "actuator":
                return i
    return 0


def _fhat_lag(banks: list[Any], index: int) -> float | np.ndarray:
    """Time constant [s] of the f̂ source's response to a fault: 1/K of an observer
    with a residual gain K [1/s] (the momentum observer's), else 0.1 s."""
    gain = getattr(banks[index].observer, "gain", None) if banks else None
    if gain is None:
        return 0.1
    return 1.0 / np.asarray(gain, float)


def _accommodation_text(loop: _Loop) -> str:
    """What accommodating an actuator fault does with this controller ({joint})."""
    controller = loop.stages.controller
    mode = controller.fault_compensation
    label = _bank_label(loop.banks[loop.fhat_bank]) if loop.banks else "none"
    name = getattr(controller, "name", type(controller).__name__)
    if mode == "loop":
        return f"f̂ of {label} subtracted from the command of {{joint}} by the loop"
    if mode == "isolated":
        return f"u_c = −f̂ ({label}) switched on for {{joint}} by {name}"
    if mode == "always":
        return f"none: {name} compensates f̂ ({label}) on every joint from t = 0"
    return f"none: {name} is passive (it uses no fault estimate)"


def run_scenario(scenario: Scenario, seed: int | None = None, progress: Any = None) -> RunResult:
    """Run one scenario in memory (no files). See :func:`run_to_directory`.

    Args:
        scenario: A validated scenario.
        seed: Overrides the scenario's seed.
        progress: Optional callable ``progress(done_ticks, total_ticks)``.
    """
    seed = scenario.seed if seed is None else seed
    loop = _Loop(scenario, seed)
    steps = scenario.steps
    wall0 = time.perf_counter()
    with loop.plant:
        y: np.ndarray | None = loop.start()
        for k in range(steps):
            loop.tick(k, k * loop.period, y)
            y = loop.step(k)
            if y is None:
                break
            if progress is not None and k % 1000 == 0:
                progress(k, steps)
    return loop.finish(seed, time.perf_counter() - wall0)


def _summary(loop: _Loop, seed: int, columns: dict[str, np.ndarray], wall: float) -> dict[str, Any]:
    s = loop.scenario
    status, diverged_at, message = loop.status, loop.diverged_at, loop.message
    rows = loop.recorder.rows
    sim_time = rows * loop.period
    summary: dict[str, Any] = {
        "scenario": s.name,
        "seed": seed,
        "status": status,
        "diverged_at": diverged_at,
        "error": message,
        "sim_time": sim_time,
        "steps": rows,
        "wall_time": wall,
        "realtime_factor": sim_time / wall if wall > 0 else None,
        "robot": s.robot.model or s.robot.configuration().name,
        "modules": _modules(s),
        "joints": list(loop.joints),
        "joint_units": _joint_units(loop.model, loop.joints),
        "faults": [f.model_dump(mode="json") for f in loop.faults],
        "residuals": list(loop.recorder.residuals),
        "residual_signatures": loop.residual_rows(),
        "detections": loop.alarm_events,
        "isolations": loop.supervisor.isolations,
        "responses": loop.supervisor.events,
        "response": s.supervisor.effective_response,
    }
    if loop.task is not None:
        summary["task"] = _task_summary(loop, columns)
        summary["brakes"] = loop.brake_log
        task = loop.task
        summary["ik_timing"] = {
            "solves": task.solves,
            "mean_solve_time": task.solve_time / task.solves if task.solves else None,
            "share_of_loop": task.solve_time / wall if wall > 0 else None,
        }
    summary.update(
        run_metrics(
            columns,
            loop.joints,
            loop.faults,
            loop.supervisor.isolations,
            s.output.settling_time,
            summary["residual_signatures"],
        )
    )
    return summary


def _task_columns(loop: _Loop, columns: dict[str, np.ndarray]) -> None:
    """``tool.x/y/z`` (the true tool site, from the plant) and ``tool_ref.x/y/z`` (the
    path's position at each tick), appended to the columns."""
    task, rows = loop.task, loop.recorder.rows
    assert task is not None
    ref = np.array([task.path_sample(float(t)).position for t in columns["t"]]).reshape(-1, 3)
    for i, axis in enumerate("xyz"):
        columns[f"tool.{axis}"] = loop._tool[:rows, i].copy()
    for i, axis in enumerate("xyz"):
        columns[f"tool_ref.{axis}"] = ref[:, i].copy()


def _task_summary(loop: _Loop, columns: dict[str, np.ndarray]) -> dict[str, Any]:
    """The summary's ``task`` block (units in anat_mj/record/dictionary.py)."""
    from anat_mj.loop.task_reference import REACHABLE_TOLERANCE
    from anat_mj.task import metrics

    task = loop.task
    assert task is not None
    t = columns["t"]
    tool = np.stack([columns[f"tool.{a}"] for a in "xyz"], axis=1)
    ref = np.stack([columns[f"tool_ref.{a}"] for a in "xyz"], axis=1)
    onsets = [f.onset for f in loop.faults]
    onset = min(onsets) if onsets else None
    path = task.path
    t_path = t - task.start
    on_path = t_path >= 0
    out: dict[str, Any] = {
        "solver": loop.scenario.ik.solver,
        "ik_rate": loop.scenario.ik.rate,
        "tool_rmse": metrics.tool_rmse(tool[on_path], ref[on_path]) if on_path.any() else None,
        "tool_max_error": metrics.tool_max_error(tool[on_path], ref[on_path])
        if on_path.any()
        else None,
        "tool_rmse_post_fault": _finite(metrics.tool_rmse_post_fault(t, tool, ref, onset)),
        "completion_tolerance": metrics.DEFAULT_COMPLETION_TOLERANCE,
        "completed": False,
        "iso_ap": None,
        "iso_rp": None,
        "iso_ap_max": None,
        "iso_rp_max": None,
        "iso_cycles": path.cycles,
        "ik_max_error": task.max_position_error,
        "reachable": task.max_position_error <= REACHABLE_TOLERANCE,
        "braked": [b["joint"] for b in loop.brake_log],
        "min_obstacle_distance": None,
        "obstacle_contact_ticks": loop.obstacle_contact_ticks,
        "obstacle_contact": loop.obstacle_contact_ticks > 0,
    }
    if on_path.any():
        out["completed"] = metrics.completed(t_path[on_path], tool[on_path], path)
        attained = metrics.attained_positions(t_path[on_path], tool[on_path], path)
        stats = metrics.iso9283(path.waypoints, attained)
        out["iso_ap"] = [_finite(v) for v in stats.ap]
        out["iso_rp"] = [_finite(v) for v in stats.rp]
        out["iso_ap_max"] = (
            _finite(float(np.nanmax(stats.ap))) if np.isfinite(stats.ap).any() else None
        )
        out["iso_rp_max"] = (
            _finite(float(np.nanmax(stats.rp))) if np.isfinite(stats.rp).any() else None
        )
    names = obstacle_names(loop.scenario)
    if names:
        q = np.stack([columns[f"q.{j}"] for j in loop.joints], axis=1)
        out["min_obstacle_distance"] = metrics.min_obstacle_distance(loop.model, q, names)
    return out


def _finite(value: float) -> float | None:
    """JSON has no NaN: None for a figure that does not exist."""
    return float(value) if math.isfinite(value) else None


def run_to_directory(
    scenario: Scenario,
    out: Path,
    *,
    seed: int | None = None,
    rerun: bool | None = None,
    scenario_yaml: str = "",
    progress: Any = None,
) -> RunResult:
    """Run a scenario and write its run directory (timeseries.parquet,
    summary.json, and run.rrd unless recording is off).

    Args:
        scenario: A validated scenario.
        out: The run directory to write (replaced if it holds an earlier run).
        seed: Overrides the scenario's seed.
        rerun: Record run.rrd; None takes the scenario's ``output.rerun``.
        scenario_yaml: The scenario's text, stored in the recording.
        progress: Optional callable ``progress(done_ticks, total_ticks)``.
    """
    result = run_scenario(scenario, seed=seed, progress=progress)
    record = scenario.output.rerun if rerun is None else rerun
    write_result(
        result,
        out,
        record=record,
        scenario_yaml=scenario_yaml,
        body_rate_hz=scenario.output.body_rate_hz,
    )
    return result


def write_result(
    result: RunResult,
    out: Path,
    *,
    record: bool,
    scenario_yaml: str = "",
    body_rate_hz: float = 50.0,
) -> Path:
    """Write a finished run's directory (atomically), with run.rrd if ``record``.

    Returns:
        The run directory, also set as ``result.run_dir``.
    """

    def write_rrd(directory: Path) -> None:
        from anat_mj.record.rerun import write_recording

        write_recording(
            directory,
            result.model,
            result.columns,
            result.summary,
            scenario_yaml,
            body_rate_hz=body_rate_hz,
        )

    result.run_dir = write_run_directory(
        out, result.columns, result.summary, extra=write_rrd if record else None
    )
    return result.run_dir
