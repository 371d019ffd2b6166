"""The Python API: :func:`load`, :func:`run` and :func:`sweep` (re-exported as
``anat_mj.load``, ``anat_mj.run``, ``anat_mj.sweep``).

Overrides are written as a sweep file's axes write key paths
(``{"faults[0].magnitude": 0.1, "controller.kp[1]": 8.0}``) and are applied to the
scenario's mapping *before* validation, so an overridden scenario is checked exactly
like a file: a ScenarioError names the key that does not fit.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from anat_mj.config.scenario import Scenario, read_yaml
from anat_mj.errors import ScenarioError
from anat_mj.loop.result import RunResult
from anat_mj.loop.validate import parse_scenario

__all__ = ["SweepResult", "load", "run", "sweep"]


def _with_overrides(
    data: dict[str, Any], overrides: Mapping[str, Any] | None, source: str
) -> dict[str, Any]:
    from anat_mj.sweeps.keypath import KeyPathError, set_path

    if not overrides:
        return data
    data = copy.deepcopy(data)
    for key, value in overrides.items():
        try:
            set_path(data, str(key), copy.deepcopy(value))
        except KeyPathError as exc:
            raise ScenarioError(f"{source}: overrides[{key!r}]: {exc}") from None
    return data


def load(
    path_or_dict: str | Path | Mapping[str, Any],
    *,
    overrides: Mapping[str, Any] | None = None,
) -> Scenario:
    """Read and validate a scenario.

    Parameters
    ----------
    path_or_dict : str, Path or mapping
        A scenario YAML file, or the scenario as a mapping (relative file names in
        it, such as a detector's calibration, are relative to the working directory).
    overrides : mapping, optional
        Key path → value, applied before validation.

    Returns
    -------
    Scenario
        The validated, frozen scenario.

    Raises
    ------
    ScenarioError
        Naming the file (or ``<dict>``), the key path and what was expected.
    """
    if isinstance(path_or_dict, Mapping):
        data, source, base = copy.deepcopy(dict(path_or_dict)), "<dict>", Path.cwd()
    elif isinstance(path_or_dict, (str, Path)):
        path = Path(path_or_dict)
        data, source, base = read_yaml(path), str(path), path.parent
    else:
        raise ScenarioError(
            "anat_mj.load: expected a scenario file path or a mapping, "
            f"got {type(path_or_dict).__name__}"
        )
    return parse_scenario(_with_overrides(data, overrides, source), source, base_dir=base)


def run(
    scenario_or_path: Scenario | str | Path | Mapping[str, Any],
    *,
    seed: int | None = None,
    overrides: Mapping[str, Any] | None = None,
    record: bool | str | Path = False,
) -> RunResult:
    """Run one scenario in memory.

    Parameters
    ----------
    scenario_or_path : Scenario, str, Path or mapping
        A validated scenario, or anything :func:`load` takes.
    seed : int, optional
        Overrides the scenario's seed (>= 0).
    overrides : mapping, optional
        Key path → value (see :func:`load`); with a Scenario, applied to its mapping
        and validated again.
    record : bool or path
        Also write the run directory with run.rrd: to this path, or (``True``) to
        ``runs/<name>``.

    Returns
    -------
    RunResult
        Typed summary, columns, ``to_pandas()``, ``plot()``, ``show()``, ``save()``.

    Raises
    ------
    RunInterrupted
        Ctrl-C (SIGINT) or SIGTERM during the run: the loop stops at its next control
        tick and this KeyboardInterrupt is raised, carrying the run so far as
        ``.result`` (status ``interrupted``); with ``record``, after that run is
        written to the directory (``.result.run_dir``). A signal before the first
        tick (loading, building) is a plain KeyboardInterrupt.
    """
    from anat_mj.loop.interrupt import RunInterrupted
    from anat_mj.loop.runner import run_scenario, run_to_directory

    if isinstance(scenario_or_path, Scenario):
        scenario = scenario_or_path
        if overrides:
            data = scenario.model_dump(mode="json", exclude_unset=True)
            scenario = parse_scenario(
                _with_overrides(data, overrides, scenario.name), scenario.name
            )
        text = ""
    else:
        scenario = load(scenario_or_path, overrides=overrides)
        path = scenario_or_path if isinstance(scenario_or_path, (str, Path)) else None
        text = Path(path).read_text(encoding="utf-8") if path is not None else ""
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ScenarioError(f"anat_mj.run: seed: expected an integer >= 0, got {seed!r}")
    if record is not False:  # run_to_directory writes an interrupted run first too
        out = Path("runs") / scenario.name if record is True else Path(record)
        return run_to_directory(scenario, out, seed=seed, rerun=True, scenario_yaml=text)
    try:
        result = run_scenario(scenario, seed=seed)
    except RunInterrupted as stopped:
        stopped.result.scenario_yaml = text
        raise
    result.scenario_yaml = text
    return result


class SweepResult:
    """A finished sweep: its directory and its results table.

    Attributes:
        out: The sweep directory (results.parquet, sweep.yaml, …).
        ok, failed, skipped: Run counts.
    """

    def __init__(self, out: Path, report: Any) -> None:
        self.out = out
        self.ok, self.failed, self.skipped = report.ok, report.failed, report.skipped
        self.wall_time = report.wall_time

    def to_pandas(self) -> Any:
        """results.parquet as a ``pandas.DataFrame`` (one row per run)."""
        import pyarrow.parquet as pq

        return pq.read_table(self.out / "results.parquet").to_pandas()

    def __repr__(self) -> str:
        return f"SweepResult(out={str(self.out)!r}, ok={self.ok}, failed={self.failed})"


def sweep(
    path: str | Path,
    *,
    out: str | Path | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    batch: int | None = None,
) -> SweepResult:
    """Expand, validate and run a sweep file (``anat-mj sweep``'s engine).

    Parameters
    ----------
    path : str or Path
        The sweep YAML.
    out : str or Path, optional
        The sweep directory; default ``sweeps/<name>``.
    jobs : int, optional
        Local worker processes (default: every core).
    scheduler : str, optional
        A Dask scheduler address, or ``local:N``.
    resume : bool
        Skip runs already in ``out``.
    batch : int, optional
        At most this many compatible runs stepped in lockstep in one worker
        (``--batch``, docs/sweeps.md; default that of the CLI); 1 runs each alone.

    Returns
    -------
    SweepResult
    """
    from anat_mj.sweeps.driver import DEFAULT_BATCH, SweepOptions, run_sweep
    from anat_mj.sweeps.spec import expand, load_sweep
    from anat_mj.sweeps.validate import validate_points

    spec = load_sweep(path)
    target = Path(out) if out is not None else Path("sweeps") / spec.name
    points, _ = expand(spec)
    validate_points(points, spec.source)
    options = SweepOptions(
        out=target,
        jobs=jobs,
        scheduler=scheduler,
        resume=resume,
        progress=False,
        batch=DEFAULT_BATCH if batch is None else batch,
    )
    return SweepResult(target, run_sweep(spec, points, options))
