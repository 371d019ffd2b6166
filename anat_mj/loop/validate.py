"""Loading a scenario: both passes of its validation.

:mod:`anat_mj.config.scenario` parses the schema and knows nothing of the robot; the
checks that need it (joints, limits, timing, the faults on the plant, each stage built
and reset once) are :func:`anat_mj.loop.build.check_against_robot`, which builds the
pieces with the functions a run is built with. :func:`parse_scenario` and
:func:`load_scenario` run the schema, then those checks, then the calibration files'
fingerprints, in that order; whoever loads a scenario (the API, the CLI, a sweep's
validation and workers, calibrate, compare, the thesis tables) calls them.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from anat_mj.config.fingerprint import check_calibrations
from anat_mj.config.limits import Checks
from anat_mj.config.scenario import Scenario, parse_schema
from anat_mj.config.yaml_io import read_yaml
from anat_mj.loop.build import check_against_robot

__all__ = ["load_scenario", "parse_scenario"]


def parse_scenario(
    data: dict[str, Any],
    source: str = "<scenario>",
    base_dir: Path | None = None,
    checks: Checks | None = None,
) -> Scenario:
    """Validate a scenario mapping (both passes); raise ScenarioError.

    Args:
        data: The scenario mapping (not modified).
        source: Named in error messages (the file, or a sweep run).
        base_dir: Directory that relative file names in the scenario (a detector's
            calibration) are relative to; None leaves them as given.
        checks: Run-size limit, stale-calibration policy and whether the checks
            against the robot run (anat_mj.config.limits.Checks); None for the defaults.
    """
    checks = Checks() if checks is None else checks
    scenario = parse_schema(data, source, base_dir, checks)
    if checks.robot:
        check_against_robot(scenario, source)
    check_calibrations(scenario, source, checks)
    return scenario


def load_scenario(path: str | Path, checks: Checks | None = None) -> Scenario:
    """Read and validate a scenario file (``checks``: see :func:`parse_scenario`)."""
    path = Path(path)
    return parse_scenario(read_yaml(path), str(path), base_dir=path.parent, checks=checks)
