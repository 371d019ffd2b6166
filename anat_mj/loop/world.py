"""One world of a lockstep loop: what is its own and per world by nature.

A :class:`World` holds one run's plant, supervisor, feedback hold, reference, brakes
and event logs. Its per-tick arrays are rows of the loop's (W, n) stacks (the loop
hands them in), so the stages, which step every world at once, and the world's own
objects read and write the same memory. What runs here runs for one world only: the
reference sample, the supervisor's decisions, the hold, a brake.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from anat_mj.config.scenario import Scenario
from anat_mj.errors import SimulationDivergedError
from anat_mj.ftc.jump_hold import JumpHold
from anat_mj.ftc.supervisor import BankInfo, Supervisor
from anat_mj.loop.build import (
    BuiltRun,
    build_task,
    initial_position,
    initial_velocity,
    is_task_space,
    obstacle_names,
)
from anat_mj.loop.reference import bind_reference
from anat_mj.loop.triggers import WorldTriggers
from anat_mj.plant.encoders import EncoderConfig, encoder_arrays
from anat_mj.plant.layout import ModelLayout
from anat_mj.stages import Decision, ReferenceSample, ResidualSpec

__all__ = ["World", "WorldRows"]

#: The names of the loop's (W, n) stacks a world holds a row of.
ROWS = ("y", "y_corrected", "tau", "q_feedback", "qd", "ref_q", "ref_qd", "ref_qdd")
#: The supervisor's (n,) arrays the loop reads over every world at once.
SUPERVISOR_ROWS = ("sensor_ok", "accommodate")


class WorldRows:
    """One world's rows of the loop's stacks (views: written in place)."""

    def __init__(self, stacks: dict[str, np.ndarray], w: int) -> None:
        for key in (*ROWS, *SUPERVISOR_ROWS):
            setattr(self, key, stacks[key][w])
        self.ref = ReferenceSample(self.ref_q, self.ref_qd, self.ref_qdd)


class World:
    """One run's own objects in a lockstep loop (anat_mj.loop.lockstep).

    Parameters
    ----------
    scenario : Scenario
        The run's validated scenario.
    seed : int
        The seed it was built with.
    built : BuiltRun
        Its plant, models and stages (:func:`anat_mj.loop.build.build_run`).
    rows : WorldRows
        Its rows of the loop's stacks.
    """

    def __init__(self, scenario: Scenario, seed: int, built: BuiltRun, rows: WorldRows) -> None:
        self.scenario, self.seed = scenario, seed
        self.model, self.nominal, self.plant = built.model, built.nominal, built.plant
        self.joints, self.faults, self.period = built.joints, built.faults, built.period
        self.rows_of = rows
        sup = scenario.supervisor
        self.supervisor = Supervisor(
            self.joints,
            self.period,
            _noise_floor(built.encoder, self.nominal.model),
            response=sup.effective_response,
            guard_time=sup.guard_time,
            arbitration=sup.arbitration,
            stuck=sup.stuck,
        )
        for key in SUPERVISOR_ROWS:  # the supervisor's flags live in the loop's stacks
            row = getattr(rows, key)
            row[...] = getattr(self.supervisor, key)
            setattr(self.supervisor, key, row)
        self.status: str = "ok"
        self.diverged_at: float | None = None
        self.interrupted_at: float | None = None
        self.message: str | None = None
        self.rows = 0
        self.alarm_events: list[dict[str, Any]] = []
        self.task: Any = None
        self.hold: JumpHold | None = None
        #: Whether the loop samples the reference over the world axis (SineStack)
        self.sampled = False
        #: The faults' start/stop triggers; None where every fault has a time
        self.triggers = WorldTriggers.of(self.faults, self.period)

    # ----------------------------------------------------------------- start
    def start(self) -> np.ndarray:
        """Reset the plant; the reading at t = 0, and the reference bound."""
        s = self.scenario
        q0, qd0 = initial_position(s, self.model), initial_velocity(s, self.model)
        y = self.plant.reset(q0, qd0).copy()
        self.obstacle_geom_names = obstacle_names(s)
        if is_task_space(s):
            # the IK starts from the controller's estimate (the first reading), and a
            # total actuator failure is answered by the brake (docs/task.md)
            self.trajectory = self.task = build_task(s, self.nominal, y)
            self.tool_site = self.model.site("tool").id
            self.tool_trace = np.zeros((s.steps, 3))
            self.obstacle_geoms = {self.model.geom(g).id for g in obstacle_names(s)}
            self.obstacle_contact_ticks = 0
            self.brake_log: list[dict[str, Any]] = []
        else:
            self.trajectory = bind_reference(s.reference, self.joints, q0)
        return y

    def bind(
        self,
        specs: list[ResidualSpec],
        labels: list[str],
        remap: Any,
        accommodation: str,
        fhat_lag: float | np.ndarray,
    ) -> None:
        """After the stages' reset: the supervisor and the hold bound to the run."""
        self.specs = specs
        pairs = zip(labels, specs, strict=True)
        infos = [BankInfo(label, spec.isolates, spec.signature) for label, spec in pairs]
        sup = self.supervisor
        sup.reset(infos, remap, accommodation)
        sensor_bank = any(spec.isolates == "sensor" for spec in specs)
        if sensor_bank and sup.response == "auto":
            self.hold = JumpHold(
                self.joints,
                self.period,
                sup.noise_floor,
                nominal=self.nominal,
                torque=self.rows_of.tau,
                braked=sup.braked,
            )
            self.correction = (sup.offset, sup.gain)  # edited in place
            sup.held = self.hold.held  # one array: the supervisor reads the holds
        if self.task is not None:
            sup.enable_brakes(fhat_lag)

    # -------------------------------------------------------------- per tick
    def correct(self) -> None:
        """The supervisor's correction of the reading in the world's row (the loop
        kept the raw readings and copied them uncorrected)."""
        if self.supervisor.any_correction:
            self.supervisor.apply(self.rows_of.y, self.rows_of.y_corrected)

    def decide(self, t: float, decisions: list[Decision], fhat: np.ndarray) -> None:
        """Reference, the supervisor and the hold: the controller's input of this world
        at t [s], in its rows (the loop selected the position feedback and copied the
        velocity estimate first)."""
        rows, sup = self.rows_of, self.supervisor
        if not self.sampled:
            self.trajectory.sample(t, rows.ref)
        if sup.brakes:
            sup.observe_actuation(rows.tau, fhat, rows.ref_q, rows.q_feedback)
        if decisions:
            corrections = sup.corrections
            sup.update(t, decisions, rows.ref_q, rows.q_feedback)
            if sup.corrections != corrections:  # a correction changed at this tick
                sup.apply(rows.y, rows.y_corrected)
                np.copyto(rows.q_feedback, rows.y_corrected, where=sup.sensor_ok)
            if sup.brake_requests:
                self._brake(t)
        if self.hold is not None:
            qd = self.hold.update(
                t,
                rows.y_corrected,
                rows.q_feedback,
                rows.qd,
                sup.sensor_ok,
                self.correction,
                sup.events,
                sup.raw_believed,
            )
            if qd is not rows.qd:
                rows.qd[...] = qd

    def _brake(self, t: float) -> None:
        """Pass the supervisor's brake commands to the plant, and freeze each braked
        joint in the IK at its position feedback (what the controller knows of it)."""
        feedback = self.rows_of.q_feedback
        for j in self.supervisor.brake_requests:
            held = self.plant.brake(j)
            if self.task is not None:
                self.task.freeze(j, float(feedback[j]))
            self.brake_log.append(
                {"time": t, "joint": self.joints[j], "held": held, "feedback": float(feedback[j])}
            )
        self.supervisor.brake_requests.clear()

    def record_task(self, k: int) -> None:
        """The tool site and the obstacle contacts at tick k (truth side)."""
        data = self.plant.data
        self.tool_trace[k] = data.site_xpos[self.tool_site]
        if self.obstacle_geoms and data.ncon:
            con = data.contact
            if not self.obstacle_geoms.isdisjoint((*con.geom1, *con.geom2)):
                self.obstacle_contact_ticks += 1

    def log_alarms(self, t: float, bank: int, rising: np.ndarray, decision: Decision) -> None:
        names = self.specs[bank].names
        iso = decision.isolated
        isolated = None if iso is None else {"target": iso[0], "joint": iso[1]}
        for i in np.flatnonzero(rising):
            self.alarm_events.append({"time": t, "residual": names[i], "isolated": isolated})

    def diverged(self, exc: SimulationDivergedError) -> None:
        """The world's plant diverged: its status, message and time."""
        self.status, self.message = "diverged", str(exc)
        self.diverged_at = getattr(exc, "time", None) or self.plant.time

    def interrupted(self, signal: str, reached: float) -> None:
        """A stop signal ended the world at ``reached`` [s]: its status, message and time."""
        self.status, self.interrupted_at = "interrupted", reached
        self.message = (
            f"interrupted by {signal} at t = {reached:.6g} s of {self.scenario.duration:.6g} s"
        )

    def residual_rows(self) -> dict[str, dict[str, Any]]:
        """Each residual's bank target and signature row (the joints it fires for)."""
        rows: dict[str, dict[str, Any]] = {}
        for spec in self.specs:
            for k, name in enumerate(spec.names):
                joints = [j for j, on in zip(self.joints, spec.signature[k], strict=True) if on]
                rows[name] = {"isolates": spec.isolates, "joints": joints}
        return rows


def _noise_floor(encoder: EncoderConfig, nominal_model: mujoco.MjModel) -> np.ndarray:
    """The encoders' datasheet noise [m or rad]: the configured noise std, or the
    MJCF's, with the quantisation's own std (resolution / √12) as a floor. The
    controller may know its sensors' specifications (not their readings' truth)."""
    layout = ModelLayout.of(nominal_model)
    noise, resolution, _ = encoder_arrays(encoder, nominal_model, layout)
    return np.maximum(noise, resolution / math.sqrt(12.0))
