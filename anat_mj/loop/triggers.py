"""Fault triggers over a run: when a ``start`` or ``stop`` fires, and the onset it gives.

Timing (docs/faults.md, "Triggers"). A trigger observed in the loop (a condition, an
isolation, a brake, the tool near an obstacle) is checked at every control tick k,
once row k is recorded and before the plant steps. It *fires* at the first tick t_k at
which it holds; a condition must hold at every tick of [t_k − ``for``, t_k]. The fault
then acts from the next tick on: its onset (or end) is t_k + Δt + ``delay``, Δt the
control period. So a triggered fault is the same fault as one with that time as its
``onset``: the plant's first physics step that may use it starts there, and its first
faulty reading is read there. A cascade (``event: onset``) fires when the other fault's
onset is known, at once if that is a time: its onset is the other's onset + ``delay``,
exactly. A ``stop`` is checked from the fault's onset on. A trigger that never fires
leaves its fault out of the run (``not triggered``; no fault for the metrics).

Signals are read from the recorder's rows (ground truth included: a trigger is the
plant's side of the information wall, like the fault it starts).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from anat_mj.config.scenario import Scenario
from anat_mj.errors import ScenarioError
from anat_mj.faults.profiles import TIME_TOL
from anat_mj.faults.spec import FaultSpec
from anat_mj.faults.triggers import (
    BrakeEvent,
    Condition,
    IsolationEvent,
    ObstacleEvent,
    OnsetEvent,
    describe,
    referenced_faults,
)
from anat_mj.record.columns import JOINT_SIGNALS

__all__ = ["TICK_SIGNALS", "WorldTriggers", "check_triggers", "point_to_geom_distance"]

#: The per-joint recorder signals a condition may read at a tick (``tau_act`` is the
#: force over the step *after* the tick: it is not known when the trigger is checked).
TICK_SIGNALS = tuple(s for s in JOINT_SIGNALS if s != "tau_act")
_PER_RESIDUAL = ("residual", "threshold", "alarm")


# ------------------------------------------------------------------ validation
def check_triggers(scenario: Scenario, source: str, joints: Sequence[str]) -> None:
    """The checks of every trigger that need the scenario as a whole: signals and
    joints that exist, faults that exist, no cycle among starts; raise ScenarioError
    naming the key path. Residual names are checked when the banks are built
    (:meth:`WorldTriggers.arm`)."""
    ids = scenario.resolved_fault_ids()
    obstacles = [o.name for o in scenario.scene.obstacles]
    for i, fault in enumerate(scenario.faults):
        for edge in ("start", "stop"):
            trigger = getattr(fault, edge)
            if trigger is not None:
                where = f"{source}: faults[{i}].{edge}"
                _check_one(trigger, where, scenario, joints, ids, obstacles)
    _check_cycles(scenario, source, ids)


def _check_one(
    trigger: Any,
    where: str,
    scenario: Scenario,
    joints: Sequence[str],
    ids: list[str],
    obstacles: list[str | None],
) -> None:
    def refuse(key: str, message: str) -> None:
        raise ScenarioError(f"{where}.{key}: {message}")

    if isinstance(trigger, Condition):
        _check_signal(trigger.signal, scenario, joints, ids, lambda m: refuse("signal", m))
    elif isinstance(trigger, OnsetEvent) and trigger.fault not in ids:
        refuse("fault", f"no fault has id {trigger.fault!r}; the faults are {ids}")
    elif isinstance(trigger, (IsolationEvent, BrakeEvent)) and trigger.joint not in (None, *joints):
        refuse("joint", f"expected one of {list(joints)}, got {trigger.joint!r}")
    if isinstance(trigger, BrakeEvent) and scenario.reference.type != "tool_path":
        refuse("event", "brakes are engaged only in tool_path runs (docs/task.md)")
    if isinstance(trigger, ObstacleEvent):
        if not obstacles:
            refuse("event", "expected scene.obstacles: the scenario has none")
        named = [n for n in obstacles if n is not None]
        if trigger.obstacle is not None and trigger.obstacle not in named:
            refuse("obstacle", f"expected one of {named}, got {trigger.obstacle!r}")


def _check_signal(
    signal: str,
    scenario: Scenario,
    joints: Sequence[str],
    ids: list[str],
    refuse: Callable[[str], None],
) -> None:
    kind, _, name = signal.partition(".")
    if signal == "t":
        return
    if kind in TICK_SIGNALS:
        if name not in joints:
            refuse(f"{signal!r}: expected a joint of {list(joints)} after '{kind}.'")
    elif kind == "fault":
        if name not in ids:
            refuse(f"{signal!r}: no fault has id {name!r}; the faults are {ids}")
    elif kind == "tool":
        if name not in ("x", "y", "z"):
            refuse(f"{signal!r}: expected tool.x, tool.y or tool.z")
        if scenario.reference.type != "tool_path":
            refuse(f"{signal!r}: the tool is recorded only in tool_path runs")
    elif kind not in _PER_RESIDUAL or not name:
        known = [*(f"{s}.<joint>" for s in TICK_SIGNALS), "residual.<r>", "threshold.<r>"]
        known += ["alarm.<r>", "fault.<id>", "tool.x|y|z", "t"]
        why = " (the force over the next step, unknown at the tick)" if kind == "tau_act" else ""
        refuse(f"{signal!r}{why}: expected one of {known}")


def _check_cycles(scenario: Scenario, source: str, ids: list[str]) -> None:
    """A start that waits, through onset events and fault signals, on itself."""
    waits = {
        fid: referenced_faults(f.start) if f.start is not None else set()
        for fid, f in zip(ids, scenario.faults, strict=True)
    }
    state: dict[str, int] = {}  # 1 on the path, 2 done

    def visit(fid: str, path: list[str]) -> None:
        if state.get(fid) == 2:
            return
        if state.get(fid) == 1:
            cycle = [*path[path.index(fid) :], fid]
            i = ids.index(cycle[0])
            raise ScenarioError(
                f"{source}: faults[{i}].start: the starts wait on each other in a cycle "
                f"{' -> '.join(cycle)}, so none can fire"
            )
        state[fid] = 1
        for other in sorted(waits[fid]):
            visit(other, [*path, fid])
        state[fid] = 2

    for fid in ids:
        visit(fid, [])


# ---------------------------------------------------------------------- runtime
@dataclass
class _Pending:
    """One trigger not yet fired."""

    fault: int
    edge: str  # "start" | "stop"
    trigger: Any
    read: Callable[[int, float], float] | None = None
    since: float | None = None  # the first tick of the condition's present streak [s]
    seen: int = 0  # events of the log already looked at


@dataclass
class _Fired:
    """What the summary says of one trigger."""

    when: str
    fired_at: float | None = None
    time: float | None = None  # the onset or end it gave [s]

    def as_dict(self) -> dict[str, Any]:
        status = "not triggered" if self.fired_at is None else "triggered"
        return {"when": self.when, "status": status, "fired_at": self.fired_at}


@dataclass
class WorldTriggers:
    """One world's triggers; the loop calls :meth:`check` after recording each tick.

    Parameters
    ----------
    faults : sequence of FaultSpec
        The world's faults, ids resolved, in the plant's order.
    period : float
        The control period Δt [s].
    """

    faults: Sequence[FaultSpec]
    period: float
    pending: list[_Pending] = field(default_factory=list)
    log: dict[tuple[int, str], _Fired] = field(default_factory=dict)
    onsets: list[float | None] = field(default_factory=list)
    ends: list[float | None] = field(default_factory=list)

    @staticmethod
    def of(faults: Sequence[FaultSpec], period: float) -> WorldTriggers | None:
        """The world's triggers, or None where no fault has one (the loop's flag)."""
        if all(f.start is None and f.stop is None for f in faults):
            return None
        return WorldTriggers(faults, period)

    def arm(self, world: Any, recorder: Any, w: int) -> None:
        """Bind every trigger to the world's rows (after the plant's reset) and resolve
        what is known before the first tick (cascades of faults with a time onset).

        Raises
        ------
        ScenarioError
            A condition on a residual that no bank of the run has.
        """
        self.world, self.plant = world, world.plant
        self.onsets = [f.onset for f in self.faults]
        self.ends = [f.end for f in self.faults]
        ids = [str(f.id) for f in self.faults]
        self.pending, self.log = [], {}
        for i, f in enumerate(self.faults):
            for edge in ("start", "stop"):
                trigger = getattr(f, edge)
                if trigger is None:
                    continue
                self.log[i, edge] = _Fired(describe(trigger))
                read = None
                if isinstance(trigger, Condition):
                    read = _reader(trigger.signal, recorder, w, world, ids, f"faults[{i}].{edge}")
                self.pending.append(_Pending(i, edge, trigger, read))
        if any(isinstance(p.trigger, ObstacleEvent) for p in self.pending):
            self._obstacles = _ObstacleDistance(world)
        for i, onset in enumerate(self.onsets):
            if onset is not None:
                self._onset_known(i, onset)

    def check(self, k: int, t: float) -> None:
        """Tick k at t = k·Δt [s], its row recorded: fire what holds; the onset (or
        end) is the next tick's time, (k + 1)·Δt, + delay."""
        for p in list(self.pending):
            if p.edge == "stop" and not self._started(p.fault, t):
                continue
            if isinstance(p.trigger, OnsetEvent) or not self._holds(p, k, t):
                continue
            self._fire(p, t, (k + 1) * self.period + p.trigger.delay)

    def _started(self, i: int, t: float) -> bool:
        onset = self.onsets[i]
        return onset is not None and t >= onset - TIME_TOL

    def _holds(self, p: _Pending, k: int, t: float) -> bool:
        trigger = p.trigger
        if isinstance(trigger, Condition):
            assert p.read is not None
            value = p.read(k, t)
            value = abs(value) if trigger.abs else value
            true = value > trigger.above if trigger.above is not None else value < trigger.below
            if not true:
                p.since = None
                return False
            p.since = t if p.since is None else p.since
            return t - p.since >= trigger.hold - TIME_TOL
        if isinstance(trigger, ObstacleEvent):
            return self._obstacles.distance(trigger.obstacle) <= trigger.within
        return self._event_seen(p, trigger)

    def _event_seen(self, p: _Pending, trigger: Any) -> bool:
        """A new isolation or brake that matches, since the last look (and, for a stop,
        at or after the fault's onset)."""
        world = self.world
        events = world.supervisor.isolations if isinstance(trigger, IsolationEvent) else None
        if events is None:
            events = getattr(world, "brake_log", [])
        new, p.seen = events[p.seen :], len(events)
        start = self.onsets[p.fault] if p.edge == "stop" else None
        for e in new:
            if start is not None and e["time"] < start - TIME_TOL:
                continue
            if trigger.joint is not None and e["joint"] != trigger.joint:
                continue
            if isinstance(trigger, IsolationEvent) and trigger.target not in (None, e["target"]):
                continue
            return True
        return False

    def _fire(self, p: _Pending, fired_at: float, time: float) -> None:
        self.pending.remove(p)
        entry = self.log[p.fault, p.edge]
        entry.fired_at, entry.time = fired_at, time
        if p.edge == "start":
            self.plant.set_fault_window(p.fault, onset=time)
            self._onset_known(p.fault, time)
        else:
            self.ends[p.fault] = time
            self.plant.set_fault_window(p.fault, end=time)

    def _onset_known(self, i: int, onset: float) -> None:
        """Fault i starts at ``onset`` [s]: the cascades that wait on it fire."""
        self.onsets[i] = onset
        fid = str(self.faults[i].id)
        for p in list(self.pending):
            if isinstance(p.trigger, OnsetEvent) and p.trigger.fault == fid and p in self.pending:
                self._fire(p, onset, onset + p.trigger.delay)

    def resolved(self) -> tuple[list[FaultSpec], dict[str, dict[str, Any]]]:
        """After the run: the faults that started, with their actual onset and end (for
        the metrics), and each triggered fault's summary entry by id."""
        started, entries = [], {}
        for i, f in enumerate(self.faults):
            onset, end = self.onsets[i], self.ends[i]
            if onset is not None:
                started.append(f.model_copy(update={"onset": onset, "end": end}))
            edges = {e: self.log[i, e].as_dict() for e in ("start", "stop") if (i, e) in self.log}
            if edges:
                entries[str(f.id)] = {"onset": onset, "end": end, "trigger": edges}
        return started, entries


def _reader(
    signal: str, recorder: Any, w: int, world: Any, ids: list[str], where: str
) -> Callable[[int, float], float]:
    """Row k's value of a recorded signal (validated by :func:`check_triggers`)."""
    kind, _, name = signal.partition(".")
    if signal == "t":
        return lambda k, t: t
    if kind in TICK_SIGNALS:
        block, j = recorder.joint[kind], recorder.joints.index(name)
        return lambda k, t: float(block[k, w, j])
    if kind == "fault":
        beta, i = recorder.fault[w], ids.index(name)
        return lambda k, t: float(beta[k, i])
    if kind == "tool":
        trace, axis = world.tool_trace, "xyz".index(name)
        return lambda k, t: float(trace[k, axis])
    if name not in recorder.residuals:
        raise ScenarioError(
            f"{world.scenario.name}: {where}.signal: {signal!r}: no residual {name!r} in this "
            f"run; its residuals are {list(recorder.residuals)}"
        )
    block = {"residual": recorder.residual, "threshold": recorder.threshold}.get(kind)
    block = recorder.alarm if block is None else block
    r = recorder.residuals.index(name)
    return lambda k, t: float(block[k, w, r])


class _ObstacleDistance:
    """The tool site's distance [m] to each obstacle's surface, on the true data."""

    def __init__(self, world: Any) -> None:
        model = world.model
        self.data = world.plant.data
        self.tool = model.site("tool").id
        names = [o.name for o in world.scenario.scene.obstacles]
        geoms = [model.geom(g).id for g in world.obstacle_geom_names]
        self.geoms = dict(zip(names, geoms, strict=True))
        self.all = geoms
        self.types = model.geom_type
        self.sizes = model.geom_size

    def distance(self, name: str | None) -> float:
        d = self.data
        p = d.site_xpos[self.tool]
        geoms = self.all if name is None else [self.geoms[name]]
        return min(
            point_to_geom_distance(
                p, int(self.types[g]), self.sizes[g], d.geom_xpos[g], d.geom_xmat[g]
            )
            for g in geoms
        )


def point_to_geom_distance(
    p: np.ndarray, geom_type: int, size: np.ndarray, pos: np.ndarray, xmat: np.ndarray
) -> float:
    """Signed distance [m] from point p to a sphere or box geom's surface (negative
    inside), the geom at ``pos`` with rotation ``xmat`` (9,) row-major."""
    local = xmat.reshape(3, 3).T @ (np.asarray(p) - pos)
    if geom_type == mujoco.mjtGeom.mjGEOM_SPHERE:
        return float(np.linalg.norm(local) - size[0])
    q = np.abs(local) - size[:3]
    outside = float(np.linalg.norm(np.maximum(q, 0.0)))
    return outside if outside > 0.0 else float(q.max())
