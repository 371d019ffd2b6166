"""Several runs stepped in lockstep in one process.

:func:`run_batch` groups the scenarios by :func:`structure_key` (what the stages'
world axis needs to be shared: one control period, one joint set, the same stages
with the same parameters, joint or task space) and steps each group as one
:class:`~anat_mj.loop.lockstep.Lockstep`: every stage steps the group's worlds at
once, each world keeps its own plant (MjModel copy and MjData), fault records,
supervisor and recorder rows. The batch is the one owner of MuJoCo's process-global
callbacks (:func:`anat_mj.plant.callbacks.batch_callbacks`), which hand each call to
the world whose model it is, so faults stay inside MuJoCo's callbacks and act in their
own world only. A world that diverges, or reaches the end of its own duration, drops
out; the others go on unchanged.

A single run is the same loop with one world, so a batch returns, world for world,
the results that :func:`~anat_mj.loop.runner.run_scenario` returns for the same
scenario and seed, bit for bit (``tests/test_batch.py``);
``benchmarks/bench_batch.py`` measures the speed.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Hashable, Sequence

from anat_mj.config.scenario import Scenario
from anat_mj.errors import ScenarioError
from anat_mj.loop.build import is_task_space
from anat_mj.loop.lockstep import Lockstep, finish
from anat_mj.loop.result import RunResult

__all__ = ["run_batch", "structure_key"]


def structure_key(scenario: Scenario) -> Hashable:
    """Which scenarios step as one world axis: those with equal keys (the control
    period, the robot's module structure, the stage configurations, joint or task space)."""
    fdi = scenario.fdi.model_dump(mode="json") if scenario.fdi is not None else None
    stages = json.dumps(
        [scenario.controller.model_dump(mode="json"), fdi], sort_keys=True, default=str
    )
    period = round(scenario.timestep * scenario.substeps, 12)
    return period, scenario.robot.configuration(), stages, is_task_space(scenario)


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
        stages, gains, references, noise and durations may differ (worlds of one
        :func:`structure_key` step together, one group after another).
    seeds : sequence of int or None, optional
        One per scenario, overriding its seed (None keeps the scenario's).
    progress : callable, optional
        ``progress(done_ticks, total_ticks)`` over the longest world of each group.

    Returns
    -------
    list of RunResult
        In the order of ``scenarios``; each equals ``run_scenario(scenario, seed)``.
        ``summary["wall_time"]`` is the world's own share: an even share of its
        group's time at each tick it was live.

    Raises
    ------
    ScenarioError
        No scenario, or control periods that differ.
    """
    if not scenarios:
        raise ScenarioError("run_batch: expected at least one scenario, got none")
    if len({round(s.timestep * s.substeps, 12) for s in scenarios}) != 1:
        names = ", ".join(f"{s.name} ({s.timestep * s.substeps:g} s)" for s in scenarios)
        raise ScenarioError(
            f"run_batch: worlds stepped in lockstep need one control period, got {names}"
        )
    if seeds is None:
        seeds = [None] * len(scenarios)
    if len(seeds) != len(scenarios):
        raise ScenarioError(
            f"run_batch: expected one seed per scenario ({len(scenarios)}), got {len(seeds)}"
        )
    pairs = zip(scenarios, seeds, strict=True)
    resolved = [s.seed if seed is None else int(seed) for s, seed in pairs]
    groups: dict[Hashable, list[int]] = {}
    for i, s in enumerate(scenarios):
        groups.setdefault(structure_key(s), []).append(i)
    results: dict[int, RunResult] = {}
    for members in groups.values():
        loop = Lockstep([scenarios[i] for i in members], [resolved[i] for i in members])
        walls = loop.run(progress)
        results |= {i: finish(loop, w, walls[w]) for w, i in enumerate(members)}
    return [results[i] for i in range(len(scenarios))]
