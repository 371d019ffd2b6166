"""Several runs stepped in lockstep in one process.

:func:`run_batch` builds one world per scenario, each with its own plant (MjModel copy
and MjData), fault records, observers, detector, supervisor, controller and recorder,
exactly as :func:`anat_mj.loop.runner.run_scenario` builds one run, and advances them
tick by tick together: every world's tick, then every world's physics step. The
batch is the one owner of MuJoCo's process-global callbacks
(:func:`anat_mj.plant.callbacks.batch_callbacks`), which hand each call to the world
whose model it is, so faults stay inside MuJoCo's callbacks and act in their own
world only. A world that diverges, or reaches the end of its own duration, drops out;
the others go on unchanged.

Where the worlds' observer banks, threshold detectors and controllers are of one kind
(anat_mj.loop.stacked), their state is stacked over a world axis and one call advances
them all; each world's objects keep views of their slice, and the rest runs per world.
The arithmetic is the same, so a batch returns, world for world, the results that
:func:`run_scenario` returns for the same scenario and seed, bit for bit
(``tests/test_batch.py``); ``benchmarks/bench_batch.py`` measures the speed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack

import numpy as np

from anat_mj.config.scenario import Scenario
from anat_mj.errors import ScenarioError, SimulationDivergedError
from anat_mj.loop.runner import RunResult, _Loop
from anat_mj.loop.stacked import (
    StackedBank,
    StackedDetectors,
    StackedMomentum,
    StackedPD,
    StackedSliding,
    controller_stack_key,
    observer_stack_key,
    stackable_controllers,
    stackable_detectors,
    stacked_controllers,
    stacked_observers,
)
from anat_mj.loop.stacked.copies import RowCopies, RowCopy, RowSelects, row_copies
from anat_mj.loop.stacked.physics import StackedPhysics
from anat_mj.loop.stacked.records import StackedRecords
from anat_mj.loop.stacked.references import StackedReferences
from anat_mj.stages import ControlInput
from anat_mj.plant.callbacks import batch_callbacks

__all__ = ["run_batch"]


def _check_lockstep(scenarios: Sequence[Scenario]) -> None:
    """Every world must share one control period [s]."""
    if not scenarios:
        raise ScenarioError("run_batch: expected at least one scenario, got none")
    periods = {round(s.timestep * s.substeps, 12) for s in scenarios}
    if len(periods) != 1:
        names = ", ".join(f"{s.name} ({s.timestep * s.substeps:g} s)" for s in scenarios)
        raise ScenarioError(
            f"run_batch: worlds stepped in lockstep need one control period, got {names}"
        )


class _StackedStages:
    """The batch's observers, detectors and controllers: stacked where the worlds'
    stages allow it (anat_mj.loop.stacked), per world otherwise. Observers are grouped
    per bank position by :func:`observer_stack_key`, controllers by
    :func:`controller_stack_key`; a group of one runs per world. ``live`` is the
    batch's (W,) bool mask of live worlds, read by the C tables (default: all)."""

    def __init__(self, loops: list[_Loop], live: np.ndarray | None = None) -> None:
        self.loops = loops
        if live is None:
            live = np.ones(len(loops), bool)
        self.banks: list[tuple[list[int], StackedBank | StackedMomentum]] = []
        self.detectors: list[tuple[list[int], int, StackedDetectors]] = []
        stacked, detected = self._stack_observers()
        #: per world, per bank: (advanced in a stack, decided in a stack), fixed for the run
        self.plan = [
            [((w, b) in stacked, (w, b) in detected) for b in range(len(loop.banks))]
            for w, loop in enumerate(loops)
        ]
        #: per world: every bank advanced and decided in a stack (nothing per world)
        self._stacked = [bool(loop.banks) and all(a and d for a, d in self.plan[w])
                         for w, loop in enumerate(loops)]  # fmt: skip
        self._bind_inputs()
        self._corrections = self._correction_copies(live)
        self.controllers: list[tuple[list[int], StackedSliding | StackedPD]] = []
        self._stack_controllers()
        self._limits: list[tuple[StackedSliding | StackedPD, tuple]] = []
        #: per world: whether its torque limits are applied over a stack
        self._limited = [False] * len(loops)
        for worlds, controllers in self.controllers:
            limits = self._stacked_limit(worlds, live)
            if limits is not None:
                self._limits.append((controllers, limits))
                for w in worlds:
                    self._limited[w] = True

    def _stack_observers(self) -> tuple[set[tuple[int, int]], set[tuple[int, int]]]:
        """The observer and detector stacks, per bank position; the (world, bank) pairs
        advanced in a stack, and those decided in one."""
        loops = self.loops
        stacked: set[tuple[int, int]] = set()
        for b in range(max(len(loop.banks) for loop in loops)):
            groups: dict[tuple, list[int]] = {}
            for w, loop in enumerate(loops):
                key = observer_stack_key(loop.banks[b].observer) if b < len(loop.banks) else None
                if key is not None:
                    groups.setdefault(key, []).append(w)
            for worlds in groups.values():
                observers = stacked_observers([loops[w].banks[b].observer for w in worlds])
                if observers is None:
                    continue
                self.banks.append((worlds, observers))
                stacked.update((w, b) for w in worlds)
                detectors = [loops[w].banks[b].detector for w in worlds]
                if stackable_detectors(detectors):
                    self.detectors.append((worlds, b, StackedDetectors(detectors)))
        return stacked, {(w, b) for worlds, b, _ in self.detectors for w in worlds}

    def _bind_inputs(self) -> None:
        """What the stacks read every tick, bound once: the loops' own arrays, and the
        stacked observers' outputs (one object for the run, views of the stack)."""
        loops = self.loops
        self._bank_inputs = []
        for worlds, bank in self.banks:
            inputs = ([loops[w].y_corrected for w in worlds], [loops[w].tau for w in worlds])
            bank.bind(*inputs)
            self._bank_inputs.append(inputs)
        for w, loop in enumerate(loops):
            for b, (in_stack, _) in enumerate(self.plan[w]):
                if in_stack:
                    loop._outs[b] = loop.banks[b].observer._output
        self._detector_inputs = []
        for worlds, b, detectors in self.detectors:
            outs = [loops[w]._outs[b] for w in worlds]
            detectors.bind(outs)
            self._detector_inputs.append(outs)

    def _correction_copies(self, live: np.ndarray) -> RowCopies | None:
        """``Supervisor.correct``'s two copies for every world in one table: the raw
        reading into the supervisor's history ring, and into the corrected reading
        (which the supervisor then corrects in place where it has a correction). The
        reading is the plant's own array (what the last step returned a copy of)."""
        copies = []
        for w, loop in enumerate(self.loops):
            sup, y = loop.supervisor, loop.plant.truth.y
            copies.append(RowCopy(y, sup._hist, w, ring=True))
            copies.append(RowCopy(y, loop.y_corrected, w, rows=False))
        try:
            return RowCopies(copies, live)
        except (OSError, ValueError):  # no library, or a reading that is not plain
            return None

    def _stack_controllers(self) -> None:
        """The controller stacks, one per :func:`controller_stack_key` of two or more."""
        kinds: dict[tuple, list[int]] = {}
        for w, loop in enumerate(self.loops):
            key = controller_stack_key(loop.stages.controller)
            if key is not None:
                kinds.setdefault(key, []).append(w)
        for worlds in kinds.values():
            controllers = [self.loops[w].stages.controller for w in worlds]
            if stackable_controllers(controllers):
                self.controllers.append((worlds, stacked_controllers(controllers)))

    def _stacked_limit(self, worlds: list[int], live: np.ndarray) -> tuple | None:
        """(the limits, their negatives, a scratch stack, the copies into each world's
        torque) for one controller stack; None without the C library."""
        limit = np.stack([self.loops[w].nominal.torque_limit for w in worlds])
        clipped = np.zeros_like(limit)
        copies = [RowCopy(clipped[i], self.loops[w].tau, w, False) for i, w in enumerate(worlds)]
        table = row_copies(copies, live)
        return None if table is None else (limit, -limit, clipped, table)

    def observe(self, k: int, live: list[int], readings: list[np.ndarray]) -> None:
        """Tick k's corrected readings, observer outputs and decisions of every live
        world, left in each loop's ``_outs`` and ``_decisions``."""
        loops, tabled = self.loops, self._corrections is not None
        if self._corrections is not None:
            self._corrections(k)  # the raw readings kept, and copied uncorrected
        for w in live:
            loop = loops[w]
            sup = loop.supervisor
            if not tabled or sup._k != k:
                sup.correct(readings[w], loop.y_corrected)
                continue
            sup._k += 1  # Supervisor.correct, but for the copies the table made
            if sup.any_correction:
                sup.apply(readings[w], loop.y_corrected)
        for (_, bank), (ys, taus) in zip(self.banks, self._bank_inputs, strict=True):
            bank.update(ys, taus)
        for w in live:
            if self._stacked[w]:
                continue  # its outputs are its stacks' (set once), its decisions below
            loop = loops[w]
            t = k * loop.period
            if not loop.banks:
                loop.velocity.update(loop.y_corrected)
                continue
            for b, (entry, (in_stack, decided)) in enumerate(
                zip(loop.banks, self.plan[w], strict=True)
            ):
                if not in_stack:
                    loop._outs[b] = entry.observer.update(t, loop.y_corrected, loop.tau)
                if not decided:
                    loop._decisions[b] = entry.detector.update(t, loop._outs[b])
        for (worlds, b, detectors), outs in zip(self.detectors, self._detector_inputs, strict=True):
            t = k * loops[worlds[0]].period
            for w, decision in zip(worlds, detectors.update(t, outs), strict=True):
                if decision is not None:
                    loops[w]._decisions[b] = decision

    def control(self, live: list[int], inputs: dict[int, ControlInput]) -> dict[int, np.ndarray]:
        """Each live world's controller torque for its input (stacked where allowed)."""
        torques: dict[int, np.ndarray] = {}
        for worlds, controllers in self.controllers:
            controllers.compute([inputs.get(w) for w in worlds])
            for i, w in enumerate(worlds):
                if w in inputs:
                    torques[w] = controllers.torque(i)
        for w in live:
            if w not in torques:
                torques[w] = self.loops[w].stages.controller.compute(inputs[w])
        return torques

    def limit(self, live: list[int], torques: dict[int, np.ndarray]) -> None:
        """Each live world's torque through its loop's compensation and limits into its
        ``tau`` (``_Loop.limit``): over each controller stack at once, then per world
        where the loop compensates, or the controller is not stacked."""
        loops, limited = self.loops, self._limited
        for controllers, (limit, negative, clipped, table) in self._limits:
            np.minimum(controllers.torques, limit, out=clipped)
            np.maximum(clipped, negative, out=clipped)
            table()
        for w in live:
            loop = loops[w]
            if not limited[w] or (loop._loop_compensates and loop.supervisor.any_accommodation):
                loop.limit(torques[w], loop._outs)

    def drop(self, worlds: set[int]) -> None:
        """Worlds that ended leave their observer and detector stacks (each stack stops
        advancing them per world; see its ``freeze``), so the stacks go on without them."""
        stacks = [*self.banks, *((members, dets) for members, _, dets in self.detectors)]
        for members, stack in stacks:
            for i, w in enumerate(members):
                if w in worlds:
                    stack.freeze(i)


class _FeedbackSelect:
    """Every world's position feedback in one C call (``_Loop.decide``'s two copies):
    the corrected reading where the sensor is believed, the primary estimate elsewhere,
    for the worlds whose primary output is a stack's (or the reading itself, without
    banks), whose arrays stay the same objects."""

    def __init__(self, loops: list[_Loop], plan: list[list[tuple[bool, bool]]], live: np.ndarray):
        rows, self.selected = [], [False] * len(loops)
        for w, loop in enumerate(loops):
            if loop.banks and not plan[w][0][0]:
                continue  # a per-world observer: its output may be new arrays
            qhat = loop._outs[0].qhat
            rows.append((loop.supervisor.sensor_ok, loop.y_corrected, qhat, loop.q_feedback, w))
            self.selected[w] = True
        try:
            self._selects: RowSelects | None = RowSelects(rows, live) if rows else None
        except (OSError, ValueError):
            self._selects = None
        if self._selects is None:
            self.selected = [False] * len(loops)

    def __call__(self) -> list[bool]:
        """Select every live world's feedback; per world, whether it was selected."""
        if self._selects is not None:
            self._selects()
        return self.selected


def run_batch(
    scenarios: Sequence[Scenario],
    seeds: Sequence[int | None] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[RunResult]:
    """Run several scenarios in lockstep, one world each.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Validated scenarios. They must share the control period; robots, faults,
        stages, gains, references, noise and durations may differ.
    seeds : sequence of int or None, optional
        One per scenario, overriding its seed (None keeps the scenario's).
    progress : callable, optional
        ``progress(done_ticks, total_ticks)`` over the longest world.

    Returns
    -------
    list of RunResult
        In the order of ``scenarios``; each equals ``run_scenario(scenario, seed)``.
        ``summary["wall_time"]`` is the world's own share: an even share of the
        batch's time at each tick it was live.

    Raises
    ------
    ScenarioError
        No scenario, or control periods that differ.
    """
    _check_lockstep(scenarios)
    if seeds is None:
        seeds = [None] * len(scenarios)
    if len(seeds) != len(scenarios):
        raise ScenarioError(
            f"run_batch: expected one seed per scenario ({len(scenarios)}), got {len(seeds)}"
        )
    pairs = zip(scenarios, seeds, strict=True)
    resolved = [s.seed if seed is None else int(seed) for s, seed in pairs]
    loops = [_Loop(s, seed) for s, seed in zip(scenarios, resolved, strict=True)]
    steps = [s.steps for s in scenarios]
    walls = np.zeros(len(loops))
    clock = time.perf_counter
    native = all(loop.plant.native_capable for loop in loops)
    with batch_callbacks(f"run_batch({len(loops)} worlds)", native), ExitStack() as stack:
        for loop in loops:
            stack.enter_context(loop.plant)
        readings = [loop.start() for loop in loops]
        live = [w for w in range(len(loops)) if steps[w] > 0]
        live_mask = np.zeros(len(loops), bool)  # read by the C tables
        live_mask[live] = True
        stages = _StackedStages(loops, live_mask)
        records = StackedRecords(loops, stages.plan, stages.detectors, live_mask)
        references = StackedReferences(loops, live_mask)
        feedback = _FeedbackSelect(loops, stages.plan, live_mask)
        physics = StackedPhysics(
            [loop.plant for loop in loops], [loop.tau for loop in loops], live_mask
        )
        longest = max(steps)
        k, shared = 0, 0.0
        while live:
            t0 = clock()
            references.sample(k)  # the sine references, for decide
            stages.observe(k, live, readings)  # every world's observers and detectors
            selected = feedback()  # every world's position feedback, where it can
            inputs: dict[int, ControlInput] = {}
            for w in live:
                loop = loops[w]
                t = k * loop.period
                u = loop.decide(t, readings[w], loop._outs, loop._decisions, not selected[w])
                inputs[w] = u
            stages.limit(live, stages.control(live, inputs))
            records.before_step(k, readings)
            for w, y in physics.step(live):
                if isinstance(y, SimulationDivergedError):
                    loops[w].diverged(k, y)
                    live_mask[w] = False
                elif k + 1 < steps[w]:
                    readings[w] = y
            shared += (clock() - t0) / len(live)  # each live world's share of the tick
            records.after_step(k)  # the worlds whose step succeeded
            still = []
            for w in live:
                if live_mask[w] and k + 1 < steps[w]:
                    still.append(w)
                else:
                    live_mask[w] = False
                    walls[w] = shared  # the shares of the ticks it was live
            if len(still) < len(live):
                stages.drop(set(live) - set(still))
            live = still
            k += 1
            if progress is not None and k % 1000 == 0:
                progress(k, longest)
        physics.close()
    return [
        loop.finish(seed, float(wall))
        for loop, seed, wall in zip(loops, resolved, walls, strict=True)
    ]
