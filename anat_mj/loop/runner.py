"""One scenario → one run: a lockstep loop of one world (anat_mj.loop.lockstep), and
its run directory. SIGINT or SIGTERM stops a run at its next control tick and keeps
what it ran (anat_mj.loop.interrupt)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from anat_mj.config.scenario import Scenario
from anat_mj.loop.interrupt import RunInterrupted, stop_on_signals
from anat_mj.loop.lockstep import Lockstep, finish
from anat_mj.loop.result import RunResult

__all__ = ["native_line", "run_scenario", "run_to_directory"]


def native_line() -> str:
    """Which paths a run takes, C or Python, and why, in one line (``anat-mj run``
    prints it once): MuJoCo's hooks, the nominal-model evaluations, the physics step."""
    from anat_mj.model.evaluate import native_evaluations
    from anat_mj.plant.native import callbacks_line, native_status
    from anat_mj.plant.stack import native_physics

    hooks = native_status()
    reasons = [r for r in (native_evaluations(), native_physics()) if isinstance(r, str)]
    if not reasons:
        return f"{callbacks_line()}; nominal models and physics steps in C too"
    why = hooks.split(": ", 1)[1]
    if hooks.startswith("python") and set(reasons) == {why}:  # one reason for all
        return (
            f"plant callbacks, nominal models and physics steps in Python ({why}): "
            "the same results as in C, slower"
        )
    return f"{callbacks_line()}; nominal models and physics steps in Python ({reasons[0]})"


def run_scenario(scenario: Scenario, seed: int | None = None, progress: Any = None) -> RunResult:
    """Run one scenario in memory (no files): a lockstep loop of one world. See
    :func:`run_to_directory`.

    Args:
        scenario: A validated scenario.
        seed: Overrides the scenario's seed.
        progress: Optional callable ``progress(done_ticks, total_ticks)``.

    Raises:
        RunInterrupted: SIGINT or SIGTERM stopped the loop at a control tick (the
            signal only sets a flag while the loop runs: anat_mj.loop.interrupt). It
            is a KeyboardInterrupt; its ``result`` is the run up to that tick, status
            ``interrupted``. Nothing is written here.
    """
    seed = scenario.seed if seed is None else seed
    loop = Lockstep([scenario], [seed])
    # from the first tick on: a signal before it (building the run) has nothing to keep
    with stop_on_signals() as stop:
        (wall,) = loop.run(progress, stop)
    result = finish(loop, 0, wall)
    if stop.signum is not None:
        raise RunInterrupted(result, stop.signum)
    return result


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

    Raises:
        RunInterrupted: As :func:`run_scenario`, after writing the run so far to
            ``out`` (its ``result.run_dir``).
    """
    record = scenario.output.rerun if rerun is None else rerun
    try:
        result = run_scenario(scenario, seed=seed, progress=progress)
    except RunInterrupted as stopped:
        stopped.result.scenario_yaml = scenario_yaml
        stopped.result.save(out, record=record)  # the run so far, then the interrupt
        raise
    result.scenario_yaml = scenario_yaml
    result.save(out, record=record)
    return result
