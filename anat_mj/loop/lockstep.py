"""The closed loop over a world axis: W runs stepped tick by tick together.

Order of a control tick (DESIGN.md): plant → observer → detector → supervisor →
controller. Every stage steps every world at once, on the (W, n) stacks this loop
owns; each world's own objects (:class:`~anat_mj.loop.world.World`: its plant,
supervisor, hold, reference) hold rows of the same stacks. A single run is W = 1
through the same code (anat_mj.loop.runner); a batch is W worlds of one structure
(anat_mj.loop.batch). The plants stay in this module and in their worlds: stages
receive only y, the commanded torque, the reference and the nominal models.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack
from typing import Any

import numpy as np

from anat_mj.config.scenario import Scenario
from anat_mj.errors import ScenarioError
from anat_mj.ftc.history import ReadingHistory
from anat_mj.ftc.supervisor import Supervisor
from anat_mj.loop.build import build_run
from anat_mj.loop.interrupt import StopFlag, signal_name
from anat_mj.loop.reference import SineStack, stackable_sine
from anat_mj.loop.result import RunResult
from anat_mj.loop.world import ROWS, SUPERVISOR_ROWS, World, WorldRows
from anat_mj.model.nominal import NominalStack
from anat_mj.plant.callbacks import batch_callbacks
from anat_mj.plant.stack import PlantStack
from anat_mj.record.columns import ColumnRecorder
from anat_mj.stages import ControlInput, Decision, ObserverOutput, ReferenceSample, ResidualSpec

__all__ = ["Lockstep", "VelocityFilter", "finish"]


#: The fewest one-component sine references sampled as one SineStack (measured: one
#: world's sample in Python floats costs less than the stack's ten numpy calls).
SINE_STACK_MIN = 4
#: Cut-off of the velocity filter used when no observer provides q̂̇ [Hz].
VELOCITY_FILTER_HZ = 20.0


class VelocityFilter:
    """First-order filtered difference of y (W, n), for runs without an observer."""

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


class Lockstep:
    """W worlds of one structure, stepped together.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Validated scenarios with one control period, one joint set and the same stages
        (:func:`anat_mj.loop.batch.structure_key`); faults, references, noise, mismatch,
        seeds and durations may differ.
    seeds : sequence of int
        One per scenario.

    Raises
    ------
    ScenarioError
        No scenario, or scenarios that cannot share the stages' world axis.
    """

    def __init__(self, scenarios: Sequence[Scenario], seeds: Sequence[int]) -> None:
        if not scenarios:
            raise ScenarioError("Lockstep: expected at least one scenario, got none")
        built = [build_run(s, seed) for s, seed in zip(scenarios, seeds, strict=True)]
        W, n = len(built), built[0].nominal.n
        self.W, self.n, self.period = W, n, built[0].period
        self.stages = built[0].stages  # one instance of each stage steps every world
        self.banks = self.stages.banks
        self.live = np.ones(W, bool)  # the worlds still running (the stages read it)
        self.nominal = NominalStack([b.nominal for b in built], active=self.live)
        self.stacks = {key: np.zeros((W, n)) for key in ROWS}
        self.stacks |= {key: np.zeros((W, n), bool) for key in SUPERVISOR_ROWS}
        st = self.stacks
        self.worlds = [
            World(s, seed, b, WorldRows(st, w))
            for w, (s, seed, b) in enumerate(zip(scenarios, seeds, built, strict=True))
        ]
        self.steps = [s.steps for s in scenarios]
        self.ref = ReferenceSample(st["ref_q"], st["ref_qd"], st["ref_qdd"])
        self.limit_hi = self.nominal.torque_limit
        self.limit_lo = -self.nominal.torque_limit
        self.zeros = np.zeros((W, n))
        self._comp = np.zeros(n)

    # ----------------------------------------------------------------- start
    def start(self) -> None:
        """Reset every plant and stage; bind the supervisors, holds and recorder."""
        st = self.stacks
        for w, world in enumerate(self.worlds):
            st["y"][w] = world.start()
        y0 = st["y"].copy()
        controller = self.stages.controller
        controller.reset(self.nominal)
        self.specs: list[ResidualSpec] = []
        self.slices: list[slice] = []
        names: list[str] = []
        for bank in self.banks:
            spec = bank.observer.reset(self.nominal, y0.copy(), self.zeros.copy())
            if not isinstance(spec, ResidualSpec):
                raise ScenarioError(
                    f"{self.worlds[0].scenario.name}: {bank_label(bank)}: Observer.reset "
                    "must return a ResidualSpec (names, signature, isolates), got "
                    f"{type(spec).__name__}"
                )
            bank.detector.reset(self.nominal, spec)
            self.specs.append(spec)
            self.slices.append(slice(len(names), len(names) + spec.size))
            names.extend(spec.names)
        self.residual_names = tuple(names)
        self.fhat_bank = fhat_bank(self.banks, self.specs, getattr(controller, "fhat_source", None))
        labels = [bank_label(b) for b in self.banks]
        text = accommodation_text(controller, labels[self.fhat_bank] if labels else "none")
        lag = fhat_lag(self.banks, self.fhat_bank)
        self.history = ReadingHistory(Supervisor.history_size(self.period), self.W, self.n)
        for w, world in enumerate(self.worlds):
            world.bind(self.specs, labels, self._remapper(w), text, lag)
            world.residual_names = self.residual_names
            world.supervisor.share_history(self.history, w)
        self.velocity = VelocityFilter(y0, self.period)
        # without banks, the output is the corrected reading and the filtered velocity
        none_out = ObserverOutput(
            st["y_corrected"], self.velocity.v, self.zeros, np.zeros((self.W, 0))
        )
        self.outs: list[ObserverOutput] = [none_out] * max(1, len(self.banks))
        self.decisions: list[list[Decision]] = [[] for _ in self.banks]
        self.control_input = ControlInput(
            t=0.0,
            q=st["q_feedback"],
            qd=st["qd"],
            fhat=self.zeros,
            reference=self.ref,
            sensor_ok=st["sensor_ok"],
            accommodate=st["accommodate"],
        )
        self.recorder = ColumnRecorder(
            max(self.steps), self.worlds[0].joints, names,
            [[str(f.id) for f in world.faults] for world in self.worlds],
        )  # fmt: skip
        self.plants = PlantStack([w.plant for w in self.worlds], st["tau"], st["y"], self.live)
        block = self.recorder.joint  # each recorded (W, n) stack, held for the whole run
        pairs = (("y", "y"), ("qref", "ref_q"), ("qhat", "q_feedback"), ("tau_cmd", "tau"))
        self._joint_rows = [(block["q"], self.plants.q), (block["qd"], self.plants.qd)]
        self._joint_rows += [(block[name], st[key]) for name, key in pairs]
        sines = [w for w, world in enumerate(self.worlds) if stackable_sine(world.trajectory)]
        self._sines = None
        # one-component sine references, sampled over the world axis where there are
        # enough of them to pay (a few worlds sample faster one by one, in Python floats)
        if len(sines) >= SINE_STACK_MIN:
            stack = SineStack([self.worlds[w].trajectory for w in sines])
            self._sines = (sines if len(sines) < self.W else None, stack)
            for w in sines:
                self.worlds[w].sampled = True
        self._alarm_prev = [np.zeros((self.W, sl.stop - sl.start), bool) for sl in self.slices]
        self._alarm_key = [prev.tobytes() for prev in self._alarm_prev]
        self._own_alarms = [
            isinstance(getattr(bank.detector, "alarms", None), np.ndarray)
            and bank.detector.alarms.shape == prev.shape
            for bank, prev in zip(self.banks, self._alarm_prev, strict=True)
        ]
        self._loop_compensates = controller.fault_compensation == "loop"
        self._triggered = False  # whether a world has fault triggers to check per tick
        for w, world in enumerate(self.worlds):
            if world.triggers is not None:
                world.triggers.arm(world, self.recorder, w)
                self._triggered = True

    def _remapper(self, w: int) -> Callable[[int, float, float, float | None], None]:
        def remap(joint: int, scale: float, shift: float, velocity: float | None) -> None:
            for bank in self.banks:
                bank.observer.remap_sensor(w, joint, scale, shift, velocity)
            prev, v = self.velocity.prev, self.velocity.v
            prev[w, joint] = scale * prev[w, joint] + shift
            v[w, joint] *= scale

        return remap

    # -------------------------------------------------------------- per tick
    def tick(self, k: int, live: list[int]) -> None:
        """Tick k of every live world up to its torque and record row (before the step)."""
        t = k * self.period
        st, worlds = self.stacks, self.worlds
        self.history.push(st["y"])  # the raw readings, kept for identification
        st["y_corrected"][...] = st["y"]
        for w in live:  # the identified sensor faults' corrections
            worlds[w].correct()
        outs, decisions = self.outs, self.decisions
        if not self.banks:
            self.velocity.update(st["y_corrected"])  # its velocity is the output's qdhat
        for b, bank in enumerate(self.banks):
            outs[b] = out = bank.observer.update(t, st["y_corrected"], st["tau"])
            decisions[b] = bank.detector.update(t, out)
            if k == 0:
                self._check_bank(b, out, decisions[b])
        primary, fhat = outs[0], outs[self.fhat_bank].fhat
        q_feedback = st["q_feedback"]
        q_feedback[...] = primary.qhat
        np.copyto(q_feedback, st["y_corrected"], where=st["sensor_ok"])
        st["qd"][...] = primary.qdhat
        if self._sines is not None:
            self._sample_sines(t)
        for w in live:
            worlds[w].decide(t, [d[w] for d in decisions], fhat[w])
        u = self.control_input  # one object for the run: the per-tick path allocates nothing
        u.t, u.fhat = t, fhat
        tau = self.stages.controller.compute(u)
        if k == 0:
            self._check_shape("controller", "compute", "torque", tau, (self.W, self.n))
        self._limit(tau, fhat, live)
        self._record(k, t, live)
        if self._triggered:  # row k is recorded, the plant not yet stepped
            for w in live:
                triggers = worlds[w].triggers
                if triggers is not None:
                    triggers.check(k, t)

    def _check_bank(self, b: int, out: ObserverOutput, decisions: Any) -> None:
        """A stage written for one world's (n,) arrays would be broadcast over every
        world: refuse it at the first tick, naming what was expected (docs/stages.md)."""
        label = bank_label(self.banks[b])
        W, n, r = self.W, self.n, self.specs[b].size
        for name, shape in (("qhat", (W, n)), ("qdhat", (W, n)), ("fhat", (W, n)),
                            ("residuals", (W, r))):  # fmt: skip
            self._check_shape(label, "update", name, getattr(out, name), shape)
        if not isinstance(decisions, (list, tuple)) or len(decisions) != W:
            raise ScenarioError(
                f"{self.worlds[0].scenario.name}: {label}: Detector.update must return one "
                f"Decision per world ({W}), got {type(decisions).__name__}"
            )

    def _check_shape(self, stage: str, method: str, name: str, a: Any, shape: tuple) -> None:
        if not isinstance(a, np.ndarray) or a.shape != shape:
            got = a.shape if isinstance(a, np.ndarray) else type(a).__name__
            raise ScenarioError(
                f"{self.worlds[0].scenario.name}: {stage}: {method} must return {name} with "
                f"a world axis, shape {shape} (docs/stages.md), got {got}"
            )

    def _sample_sines(self, t: float) -> None:
        assert self._sines is not None
        rows, stack = self._sines
        st = self.stacks
        if rows is None:  # every world
            stack.sample(t, st["ref_q"], st["ref_qd"], st["ref_qdd"])
            return
        q, qd, qdd = (np.zeros((len(rows), self.n)) for _ in range(3))
        stack.sample(t, q, qd, qdd)
        st["ref_q"][rows], st["ref_qd"][rows], st["ref_qdd"][rows] = q, qd, qdd

    def _limit(self, tau: np.ndarray, fhat: np.ndarray, live: list[int]) -> None:
        """The controller's torque through the loop's compensation (the worlds whose
        supervisor accommodates an actuator fault) and the torque limits."""
        out = self.stacks["tau"]
        np.minimum(tau, self.limit_hi, out=out)
        np.maximum(out, self.limit_lo, out=out)
        if not self._loop_compensates:
            return
        for w in live:
            sup = self.worlds[w].supervisor
            if sup.any_accommodation:
                np.multiply(fhat[w], sup.accommodate, out=self._comp)
                np.subtract(tau[w], self._comp, out=out[w])
                np.minimum(out[w], self.limit_hi[w], out=out[w])
                np.maximum(out[w], self.limit_lo[w], out=out[w])

    def _record(self, k: int, t: float, live: list[int]) -> None:
        rec, worlds = self.recorder, self.worlds
        rec.t[k] = t
        for block, row in self._joint_rows:
            block[k] = row
        rec.joint["fhat"][k] = self.outs[self.fhat_bank].fhat
        for w in live:
            world = worlds[w]
            if world.faults:
                rec.fault[w][k] = world.plant.truth.beta
            if world.task is not None:
                world.record_task(k)
        for b, bank in enumerate(self.banks):
            sl, decisions = self.slices[b], self.decisions[b]
            rec.residual[k, :, sl] = self.outs[b].residuals
            rec.threshold[k, :, sl] = bank.detector.thresholds
            alarms = rec.alarm[k, :, sl]
            if self._own_alarms[b]:  # the detector's (W, r) alarms: each decision's row
                alarms[:] = bank.detector.alarms
            else:
                np.stack([d.alarms for d in decisions], out=alarms)
            # the alarm pattern rarely changes: comparing its bytes costs a twentieth
            # of an array comparison, which is worth it on the per-tick path
            key = alarms.tobytes()
            if key != self._alarm_key[b]:
                self._log_rising(t, b, alarms)
                self._alarm_key[b] = key
        self._row = k + 1  # the rows of every world live at this tick

    def _log_rising(self, t: float, b: int, alarms: np.ndarray) -> None:
        """Each live world's alarms that rose at t [s] into its log (bank b)."""
        prev = self._alarm_prev[b]
        for w in np.flatnonzero((alarms != prev).any(axis=1) & self.live):
            rising = alarms[w] & ~prev[w]
            if rising.any():
                self.worlds[w].log_alarms(t, b, rising, self.decisions[b][w])
        prev[:] = alarms

    def step(self, k: int, live: list[int]) -> list[int]:
        """Every live world's physics over one period; the worlds still live after it."""
        diverged = self.plants.step(live)
        tau_act = self.recorder.joint["tau_act"][k]
        tau_act[:] = self.plants.tau_act  # the force applied over the step
        still = []
        for w in live:
            if w in diverged:
                self.worlds[w].diverged(diverged[w])
                tau_act[w] = np.nan
            elif k + 1 < self.steps[w]:
                still.append(w)
                continue
            self.live[w] = False  # the world ends: its rows are the ticks recorded
            self.worlds[w].rows = self.recorder.rows[w] = self._row
        return still

    # ------------------------------------------------------------------- run
    def run(
        self, progress: Callable[[int, int], None] | None = None, stop: StopFlag | None = None
    ) -> list[float]:
        """Step every world to its end; each world's wall time [s]: a run alone its
        whole loop, a world of a batch an even share of every tick it was live.

        Parameters
        ----------
        progress : callable, optional
            ``progress(done_ticks, total_ticks)``, every 1000 ticks.
        stop : StopFlag, optional
            Read after each tick (anat_mj.loop.interrupt): once set, every live world
            ends there, with status ``interrupted`` and the rows it reached.
        """
        walls = np.zeros(self.W)
        clock = time.perf_counter
        wall0 = clock()
        flag = StopFlag() if stop is None else stop
        with self._callbacks():
            self.start()
            self.live[:] = [steps > 0 for steps in self.steps]
            live = np.flatnonzero(self.live).tolist()
            longest, k, shared = max(self.steps), 0, 0.0
            while live:
                t0 = clock()
                self.tick(k, live)
                still = self.step(k, live)
                shared += (clock() - t0) / len(live)  # each live world's share of the tick
                if len(still) != len(live):
                    for w in set(live) - set(still):
                        walls[w] = shared
                live = still
                k += 1
                if progress is not None and k % 1000 == 0:
                    progress(k, longest)
                if flag.signum is not None and live:  # the one per-tick cost of a stop
                    self.interrupt(live, flag.signum)
                    walls[live] = shared
                    live = []
        if self.W == 1:
            walls[0] = clock() - wall0
        return walls.tolist()

    def interrupt(self, live: list[int], signum: int) -> None:
        """End the live worlds after the last tick recorded, as a stop signal asked."""
        reached = self._row * self.period  # the physics ran through the last tick
        for w in live:
            self.worlds[w].interrupted(signal_name(signum), reached)
            self.live[w] = False
            self.worlds[w].rows = self.recorder.rows[w] = self._row

    def _callbacks(self) -> Any:
        """MuJoCo's global hooks: one plant owns them alone; a batch's dispatchers hand
        each call to the world whose model it is."""
        if self.W == 1:
            return self.worlds[0].plant
        stack = ExitStack()
        native = all(w.plant.native_capable for w in self.worlds)
        stack.enter_context(batch_callbacks(f"run_batch({self.W} worlds)", native))
        for world in self.worlds:
            stack.enter_context(world.plant)
        return stack


def bank_label(bank: Any) -> str:
    observer = bank.observer
    scheme = getattr(observer, "scheme", None)
    name = getattr(observer, "name", type(observer).__name__)
    return f"{name}.{scheme}" if scheme else str(name)


def fhat_bank(banks: list[Any], specs: list[ResidualSpec], source: str | None) -> int:
    """The index of the bank whose f̂ the controller gets (validated in scenario)."""
    if source is not None:
        names = [getattr(bank.observer, "name", None) for bank in banks]
        return names.index(source) if source in names else 0
    return next((i for i, spec in enumerate(specs) if spec.isolates == "actuator"), 0)


def fhat_lag(banks: list[Any], index: int) -> float | np.ndarray:
    """Time constant [s] of the f̂ source's response to a fault: 1/K of an observer
    with a residual gain K [1/s] (the momentum observer's), else (or without banks) 0.1 s."""
    gain = getattr(banks[index].observer, "gain", None) if banks else None
    return 0.1 if gain is None else 1.0 / np.asarray(gain, float)


def accommodation_text(controller: Any, label: str) -> str:
    """What accommodating an actuator fault does with this controller ({joint})."""
    name = getattr(controller, "name", type(controller).__name__)
    texts = {
        "loop": f"f̂ of {label} subtracted from the command of {{joint}} by the loop",
        "isolated": f"u_c = −f̂ ({label}) switched on for {{joint}} by {name}",
        "always": f"none: {name} compensates f̂ ({label}) on every joint from t = 0",
    }
    passive = f"none: {name} is passive (it uses no fault estimate)"
    return texts.get(controller.fault_compensation, passive)


def finish(loop: Lockstep, w: int, wall: float) -> RunResult:
    """World w's result from what the loop recorded (after its last step)."""
    from anat_mj.loop.summary import run_summary, task_columns

    world = loop.worlds[w]
    columns = loop.recorder.columns(w)
    if world.task is not None:
        task_columns(world, columns)
    summary = run_summary(world, world.seed, columns, wall)
    return RunResult(summary, columns, world.model, body_rate_hz=world.scenario.output.body_rate_hz)
