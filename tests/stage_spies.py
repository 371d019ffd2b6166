"""User stages (``module:Class``) for the runner tests: they record what they were
given, so a test can prove what a stage can and cannot reach."""

from __future__ import annotations

import gc
import types

import numpy as np

from anat_mj.control.pd import PDController
from anat_mj.observers import OBSERVERS
from anat_mj.stages import ControlInput

SEEN: list[int] = []


def reachable_ids(roots: list[object], limit: int = 200_000) -> set[int]:
    """Ids of every object reachable from ``roots`` through references, without
    descending into modules, classes or functions (their globals are shared code,
    not data handed to the stage)."""
    seen: set[int] = set()
    stack = list(roots)
    skip = (types.ModuleType, type, types.FunctionType, types.BuiltinFunctionType)
    while stack and len(seen) < limit:
        obj = stack.pop()
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        if isinstance(obj, skip):
            continue
        stack.extend(gc.get_referents(obj))
    return seen


class SpyController(PDController):
    """A PD that records the ids of everything reachable from its inputs."""

    def compute(self, u: ControlInput) -> np.ndarray:
        if len(SEEN) < 3:  # a few ticks are enough; the walk is slow
            SEEN.append(reachable_ids([self, u]))
        return super().compute(u)


class SpyObserver(OBSERVERS["stw_tosmo"]):
    """The STW-TOSM GOS bank, recording what is reachable from its inputs."""

    def update(self, t, y, tau):  # type: ignore[override]
        if len(SEEN) < 6:
            SEEN.append(reachable_ids([self, y, tau]))
        return super().update(t, y, tau)


class NanController(PDController):
    """Commands NaN torques after 0.1 s: the plant must report divergence."""

    def compute(self, u: ControlInput) -> np.ndarray:
        tau = super().compute(u)
        if u.t >= 0.1:
            tau[:] = np.nan
        return tau
