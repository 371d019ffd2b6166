"""Where a scenario's ``module:Class`` stages are looked for: the scenario's folder
first, then the folders inherited from the environment, then the Python path
(docs/extending.md). Set while a scenario is read (``resolve_relative_files``); read
by the stage registry (:mod:`anat_mj.loop.registry`) when it imports a stage's module.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["PLUGIN_PATH_ENV", "add_scenario_dir", "scenario_dirs"]

#: Folders of the scenarios that name a ``module:Class`` stage, most recent first,
#: separated by os.pathsep. An environment variable, so that worker processes (spawned
#: by sweeps, calibrate, compare) look where their parent did; users may set it too.
PLUGIN_PATH_ENV = "ANAT_MJ_PLUGIN_PATH"


def scenario_dirs() -> list[str]:
    """The folders searched for a stage's module before the Python path."""
    return [d for d in os.environ.get(PLUGIN_PATH_ENV, "").split(os.pathsep) if d]


#: The folders the user (or a parent process) set before this process loaded any
#: scenario: kept for every scenario, where earlier scenarios' folders are not (a
#: plugin must not be found next to another scenario than the one naming it).
_INHERITED_DIRS = scenario_dirs()


def add_scenario_dir(folder: str | Path) -> None:
    """Look for ``module:Class`` stages in ``folder`` first (the scenario's folder),
    then in the inherited folders; the previous scenario's folder is dropped."""
    here = str(Path(folder).resolve())
    others = [d for d in _INHERITED_DIRS if d != here]
    os.environ[PLUGIN_PATH_ENV] = os.pathsep.join([here, *others])
