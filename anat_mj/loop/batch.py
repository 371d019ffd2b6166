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

Every stage still runs per world, so a batch returns, world for world, the results
that :func:`run_scenario` returns for the same scenario and seed, bit for bit
(``tests/test_batch.py``); it is the frame in which stages vectorised over a world
axis (issue 16) replace the per-world calls, and it is not faster yet
(``benchmarks/bench_batch.py``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from contextlib import ExitStack

import numpy as np

from anat_mj.config.scenario import Scenario
from anat_mj.errors import ScenarioError
from anat_mj.loop.runner import RunResult, _Loop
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
        ``summary["wall_time"]`` is the world's own share: the time spent in its
        ticks and steps.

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
    with batch_callbacks(f"run_batch({len(loops)} worlds)"), ExitStack() as stack:
        for loop in loops:
            stack.enter_context(loop.plant)
        readings = [loop.start() for loop in loops]
        live = [w for w in range(len(loops)) if steps[w] > 0]
        longest = max(steps)
        k = 0
        while live:
            for w in live:
                t0 = clock()
                loops[w].tick(k, k * loops[w].period, readings[w])  # its solo run's t
                walls[w] += clock() - t0
            still = []
            for w in live:
                t0 = clock()
                y = loops[w].step(k)
                walls[w] += clock() - t0
                if y is not None and k + 1 < steps[w]:
                    readings[w] = y
                    still.append(w)
            live = still
            k += 1
            if progress is not None and k % 1000 == 0:
                progress(k, longest)
    return [
        loop.finish(seed, float(wall))
        for loop, seed, wall in zip(loops, resolved, walls, strict=True)
    ]
