"""The supervisor: turns the FDI banks' isolations into responses, and checks them.

It sits on the controller's side of the information wall: it sees the readings y, the
banks' decisions and signatures, the reference and the position feedback, never the
plant. Each response depends on what was isolated and identified
(docs/fault-tolerance.md):

- **Sensor, offset-like** (bias, scale, the first step of a drift): the reading is
  corrected, ``y_c = (y − c)/g``, with (c, g) identified from the reading's jump at
  isolation (:mod:`anat_mj.ftc.identify`; where bias and scale cannot be told apart,
  the mix of the two with the least expected squared error). Every bank's state of
  the joint takes the corrected reading and velocity identified *now*
  (:meth:`Observer.remap_sensor` with factor 0), so neither the correction nor what
  the observers had not absorbed of the jump is a new jump in their innovation. A
  later isolation of the same sensor (the fault grows, changes or ends) re-identifies
  from the corrected readings and composes the corrections.
- **Sensor, frozen or erratic** (stuck, constant, garbage, lost): no drift-free
  estimate exists for a joint whose only position information is its own encoder;
  by default the response is refused and logged (``stuck: refuse``); ``stuck:
  substitute`` switches the feedback to the bank's estimate anyway.
- **Actuator** (bias, loss of effectiveness): the fault estimate f̂ of the
  controller's f̂ source is compensated on that joint, by the controller itself when
  it uses f̂ (``smc_ftc``, ``stw_sosm_ftc``) or by the loop (τ − f̂_j) otherwise. An
  actuator isolation waits ``arbitration`` seconds: a sensor isolation within that
  time explains it (a reading's jump also kicks torque-domain residuals), and the
  actuator response is then not taken.
- **The guard.** Over the second half of ``guard_time`` after a response, the fault's
  residuals (its column of the isolating bank's signature) must stay below threshold
  (sensor responses); over the second half of ``guard_time`` after an actuator
  response, the joint's squared tracking error must not have doubled. Otherwise the
  response is undone and logged, and not taken again for that fault.

``response: none`` runs the same detection, identification and logging with no
action: the baseline of every tolerance comparison.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from typing import Any, Literal

import numpy as np

from anat_mj.ftc.history import ReadingHistory
from anat_mj.ftc.identify import SensorFaultEstimate, identify_sensor_fault
from anat_mj.ftc.total_failure import TOTAL_DELAY, ActuationMonitor
from anat_mj.stages import Decision

__all__ = ["BankInfo", "Supervisor"]

#: Readings kept for identification [s] (the pre-jump fit uses up to 0.1 s of them).
HISTORY = 0.4
#: Growth of the actuator guard's squared tracking error over the second half of the
#: guard window that undoes a compensation.
_GROWTH = 2.0
#: Gains of a sensor correction taken as plausible (a scale fault of −50 % to +100 %).
_GAIN_RANGE = (0.5, 2.0)
#: This many corrections of one sensor within guard_time mean the fault changes faster
#: than identification follows: the correction is undone and not taken again.
_MAX_CORRECTIONS = 3
#: Fewest readings an identification window needs (3 on each side of a jump, and a
#: margin).
_MIN_READINGS = 12
#: Readings after a jump that an ambiguous identification may wait for while the
#: joint's feedback is held (as many as identify_sensor_fault fits after a jump).
DEFER_TICKS = 60
#: Corrections smaller than these are "no correction" (the fault has ended).
_OFFSET_TOL, _GAIN_TOL = 1e-6, 1e-6


@dataclass(frozen=True)
class BankInfo:
    """What the supervisor knows of one FDI bank.

    Attributes:
        name: The bank's label for the event log (``stw_tosmo.gos``).
        isolates: ``"sensor"`` or ``"actuator"``.
        signature: (r, n) bool, the bank's signature table.
    """

    name: str
    isolates: str
    signature: np.ndarray


@dataclass
class _Guard:
    key: tuple[str, str]
    joint: int
    due: float
    bank: int
    cleared: bool = True
    baseline: float = 0.0


class Supervisor:
    """Responses to isolations, with their identification, guard and event log.

    Args:
        joint_names: ``q1..qn``.
        dt: Control period [s].
        noise_floor: (n,) encoder noise standard deviation [m or rad].
        response: ``"auto"`` (respond) or ``"none"`` (detect and log only).
        guard_time: Time a response has to clear its residuals [s].
        arbitration: Delay of an actuator response, during which a sensor isolation
            takes precedence [s].
        stuck: ``"refuse"`` or ``"substitute"`` for frozen or erratic sensors.
    """

    def __init__(
        self,
        joint_names: Sequence[str],
        dt: float,
        noise_floor: np.ndarray,
        *,
        response: Literal["auto", "none"] = "auto",
        guard_time: float = 0.5,
        arbitration: float = 0.1,
        stuck: Literal["refuse", "substitute"] = "refuse",
    ) -> None:
        self.joint_names = tuple(joint_names)
        self.index = {name: i for i, name in enumerate(self.joint_names)}
        n = len(self.joint_names)
        self.dt = dt
        self.noise_floor = np.broadcast_to(np.asarray(noise_floor, float), (n,)).copy()
        self.response = response
        self.guard_time = guard_time
        self.arbitration = arbitration
        self.stuck = stuck
        self.sensor_ok = np.ones(n, bool)
        self.accommodate = np.zeros(n, bool)
        self.offset = np.zeros(n)
        self.gain = np.ones(n)
        self.corrected = np.zeros(n, bool)
        self.any_correction = False
        self.any_accommodation = False
        #: Incremented whenever a sensor correction changes (the loop re-applies it).
        self.corrections = 0
        #: Every response decision, in order: the event log (summary ``responses``).
        self.events: list[dict[str, Any]] = []
        #: Every isolation the banks announced (summary ``isolations``).
        self.isolations: list[dict[str, Any]] = []
        #: The raw readings kept for identification (:meth:`share_history`).
        self.history = ReadingHistory(self.history_size(dt), 1, n)
        self._world = 0
        # EMA of the squared tracking error, time constant guard_time / 4 (actuator guard)
        self._track = np.zeros(n)
        self._track_gain = min(1.0, dt / max(0.25 * guard_time, dt))
        self._err = np.zeros(n)
        self._refused: set[tuple[str, str]] = set()
        #: (n,) bool, True where the supervisor gave up on a sensor's response (undone
        #: or refused after repeated corrections): its raw reading is believed.
        self.raw_believed = np.zeros(n, bool)
        #: (n,) bool, joints whose controller feedback the loop holds across a reading's
        #: jump (:class:`~anat_mj.ftc.jump_hold.JumpHold` binds its array here): while
        #: one is held, an ambiguous identification can wait for more readings.
        self.held = np.zeros(n, bool)
        self._deferred: dict[int, tuple[int, tuple[str, str], float | None, int]] = {}
        self._pending: list[tuple[float, tuple[str, str], int, float | None]] = []
        self._guards: list[_Guard] = []
        self._last_sensor: dict[int, float] = {}
        self._regime: dict[int, int] = {}  # joint → absolute tick of its last corrected jump
        self._corrected_at: dict[int, list[float]] = {}  # joint → times of its corrections
        self.banks: list[BankInfo] = []
        #: Joints braked after a total failure; ``brake_requests`` the ones the loop has
        #: still to pass to the plant (it empties the list). See :meth:`enable_brakes`.
        self.braked = np.zeros(n, bool)
        self.brake_requests: list[int] = []
        self.brakes = False
        self._remap: Callable[[int, float, float, float | None], None] = lambda *a: None

    def reset(
        self,
        banks: Sequence[BankInfo],
        remap: Callable[[int, float, float, float | None], None],
        accommodation: str = "f̂ compensated on {joint}",
    ) -> None:
        """Bind the run.

        Args:
            banks: The run's FDI banks, in order.
            remap: Moves every bank's state of a sensor into new reading coordinates
                (``x ← a·x + b``): ``remap(joint_index, a, b, velocity)``.
            accommodation: What accommodating an actuator fault does with this
                run's controller, for the event log (``{joint}`` is filled in).
        """
        self.banks = list(banks)
        self._remap = remap
        self._accommodation = accommodation

    @staticmethod
    def history_size(dt: float) -> int:
        """Ticks of raw readings kept for identification at period dt [s]."""
        return max(16, math.ceil(HISTORY / dt))

    def share_history(self, history: ReadingHistory, world: int) -> None:
        """Read the raw readings from row ``world`` of ``history``, which the loop
        pushes for every world at once (then :meth:`apply` instead of :meth:`correct`)."""
        self.history, self._world = history, world

    # ------------------------------------------------------------ per tick
    def correct(self, y: np.ndarray, out: np.ndarray) -> np.ndarray:
        """out ← the corrected readings (y where nothing is corrected); the raw
        readings are kept for identification."""
        self.history.push(y)
        return self.apply(y, out)

    def apply(self, y: np.ndarray, out: np.ndarray) -> np.ndarray:
        """out ← the corrected readings, without keeping them."""
        np.copyto(out, y)
        if self.any_correction:
            out -= self.offset
            out /= self.gain
        return out

    def update(
        self,
        t: float,
        decisions: Sequence[Decision | None],
        q_ref: np.ndarray,
        q_feedback: np.ndarray,
    ) -> None:
        """Take one tick's decisions, one per bank (None for a bank before startup)."""
        if any(g.key[0] == "actuator" for g in self._guards):  # an actuator response is under guard
            np.subtract(q_ref, q_feedback, out=self._err)
            self._err *= self._err
            self._err -= self._track
            self._err *= self._track_gain
            self._track += self._err
        for b, decision in enumerate(decisions):
            if decision is not None and decision.new_isolation and decision.isolated:
                self._isolated(t, b, decision)
        if self._deferred:
            self._due_identifications(t)
        if self._pending:
            self._due_actuators(t)
        if self._guards:
            self._check_guards(t, decisions)
        if self.brakes and self._watch:
            self._watch_total(t)

    # ------------------------------------------------------------- decisions
    def _entry(self, t: float, key: tuple[str, str], bank: int, **extra: Any) -> dict[str, Any]:
        bank_name = self.banks[bank].name if self.banks else None
        return {"time": t, "target": key[0], "joint": key[1], "bank": bank_name, **extra}

    def _event(self, t: float, key: tuple[str, str], bank: int, action: str, **extra: Any) -> None:
        self.events.append(self._entry(t, key, bank, action=action, **extra))

    def _isolated(self, t: float, bank: int, decision: Decision) -> None:
        key, magnitude = decision.isolated, decision.magnitude
        assert key is not None
        self.isolations.append(self._entry(t, key, bank, magnitude=magnitude))
        j = self.index.get(key[1])
        if j is None:
            return
        if key[0] == "sensor":
            kind = self._sensor(t, bank, key, j, magnitude)
            if kind == "none":
                return  # no jump in the reading: no sensor fault to explain anything
            self._last_sensor[j] = t
            explained = (
                f"none: the sensor fault on {key[1]} isolated within {self.arbitration:g} s "
                "explains this torque residual"
            )
            for _, pending_key, pending_bank, pending_magnitude in self._pending:
                self._event(t, pending_key, pending_bank, explained, magnitude=pending_magnitude)
            self._pending = []
        elif key[0] == "actuator":
            recent = [s for s in self._last_sensor.values() if t - s <= self.arbitration]
            if not recent:
                self._pending.append((t + self.arbitration, key, bank, magnitude))
                return
            why = f"isolated {t - max(recent):.3f} s before explains this torque residual"
            self._event(t, key, bank, f"none: a sensor fault {why}", magnitude=magnitude)

    def _due_actuators(self, t: float) -> None:
        due = [p for p in self._pending if t + 1e-12 >= p[0]]
        self._pending = [p for p in self._pending if t + 1e-12 < p[0]]
        for _, key, bank, magnitude in due:
            self._actuator(t, bank, key, self.index[key[1]], magnitude)

    # ---------------------------------------------------------------- sensor
    def _window_start(self, j: int) -> int:
        """The first tick an identification of j reads: 0.15 s back, and after the last
        jump already corrected for (that jump is not this isolation's)."""
        return max(self.history.k - round(0.15 / self.dt), self._regime.get(j, -1) + 4)

    def _identify(self, j: int, start: int) -> tuple[SensorFaultEstimate, int]:
        """Identify j's fault from the raw readings since absolute tick ``start`` (or the
        oldest kept); also returns the absolute tick of the first reading after the jump."""
        window, first = self.history.window(self._world, start)
        estimate = identify_sensor_fault(window[:, j], self.dt, noise_floor=self.noise_floor[j])
        return estimate, first + estimate.jump_index

    def _due_identifications(self, t: float) -> None:
        """Re-identify the deferred sensors; correct one once its slopes tell bias from
        scale, once it has :data:`DEFER_TICKS` readings after its jump, or once its
        feedback is no longer held."""
        for j, (bank, key, magnitude, jump_tick) in list(self._deferred.items()):
            estimate, _ = self._identify(j, self._window_start(j))
            ripe = self.history.k - jump_tick >= DEFER_TICKS or not self.held[j]
            if ripe or estimate.gain_resolved or estimate.kind != "offset":
                del self._deferred[j]
                self._sensor(t, bank, key, j, magnitude, final=True)

    def _sensor(
        self,
        t: float,
        bank: int,
        key: tuple[str, str],
        j: int,
        magnitude: float | None,
        final: bool = False,
    ) -> str:
        """Identify and correct (or refuse, or defer); returns the identified kind."""
        log = partial(self._event, t, key, bank)
        if key in self._refused:
            log("none: this response was undone by the guard before")
            return "refused"
        start = self._window_start(j)
        if self.history.k - start < _MIN_READINGS:
            if j in self._regime:  # another bank, or the same episode, a few ticks on
                log("none: the jump of this sensor is corrected already")
                return "offset"
            log("none: too few readings yet to identify the fault")
            return "none"
        estimate, jump_tick = self._identify(j, start)
        info = {"magnitude": magnitude, "identified": estimate.kind}
        if estimate.kind == "none":
            log("none: no jump in the reading, so no sensor fault to correct", **info)
            return "none"
        if estimate.kind in ("frozen", "erratic"):
            log(self._replacement(j, key, estimate.kind), **info)
            return estimate.kind
        if (
            not final
            and not estimate.gain_resolved
            and self.response == "auto"
            and self.held[j]
            and self.history.k - jump_tick < DEFER_TICKS
        ):
            # the controller does not see the jump while it is held: waiting costs
            # nothing, and more readings after the jump may tell bias from scale
            self._deferred[j] = (bank, key, magnitude, jump_tick)
            log(
                "identification deferred: bias and scale not told apart yet; the "
                f"feedback stays held for up to {DEFER_TICKS * self.dt:g} s after the jump",
                **info,
            )
            return estimate.kind
        # the fit relates the readings after the jump to those before, which were
        # under the correction then in force (y = g0·q + c0): compose the two
        c0, g0 = self.offset[j], self.gain[j]
        gain = estimate.gain * g0
        offset = estimate.offset + estimate.gain * c0
        info.update(offset=offset, gain=gain)
        if self.response == "none":
            log("none (response: none)", **info)
            return estimate.kind
        if not _GAIN_RANGE[0] <= gain <= _GAIN_RANGE[1]:
            log(f"none: an identified gain of {gain:.4g} is implausible", **info)
            return estimate.kind
        recent = [c for c in self._corrected_at.get(j, []) if t - c < self.guard_time]
        if len(recent) >= _MAX_CORRECTIONS - 1:
            # the fault changes faster than identification follows: stop chasing it
            self._refuse(key)
            self._back_to_raw(j)
            self._drop_guards(key)
            log(
                f"guard: response undone ({_MAX_CORRECTIONS} corrections of {key[1]} within "
                f"{self.guard_time:g} s: the fault changes faster than identification follows)",
                **info,
            )
            return estimate.kind
        self._corrected_at[j] = [*recent, t]
        # the total correction y_c = (y − offset)/gain, on top of (c0, g0); the velocity
        # and reading now, identified after the jump (raw units), into its coordinates
        velocity = estimate.velocity_now / gain
        position = (estimate.position_now - offset) / gain
        self._compose(j, (offset - c0) / g0, gain / g0, velocity, position)
        self._regime[j] = jump_tick
        # the new guard judges the composed correction; an earlier one of this sensor
        # would take the fault's change (what this correction answers) for a failure
        self._drop_guards(key)
        self._guards.append(_Guard(key, j, t + self.guard_time, bank))
        if estimate.gain == 1.0:
            kind = "bias"
        elif estimate.offset == 0.0:
            kind = "scale"
        else:
            lam = 1.0 - estimate.offset / estimate.jump
            kind = f"mix of bias and scale (scale weight {lam:.2f})"
        told = "" if estimate.gain_resolved else " (bias and scale not told apart)"
        log(
            f"reading of {key[1]} corrected as a {kind}: (y − ({offset:+.6g})) / {gain:.6g}{told}",
            **info,
        )
        return estimate.kind

    def _replacement(self, j: int, key: tuple[str, str], kind: str) -> str:
        """The response to a frozen or erratic reading of j, and its log entry."""
        if self.response == "none":
            return "none (response: none)"
        if self.stuck == "refuse":
            return (
                f"none: the reading is {kind} and no estimate of {key[1]} stays "
                "bounded without its own encoder (docs/fault-tolerance.md); response refused"
            )
        self.sensor_ok[j] = False
        return (
            f"position feedback of {key[1]} switched to the bank's estimate "
            "(stuck: substitute; unbounded drift, docs/fault-tolerance.md)"
        )

    def _back_to_raw(self, j: int) -> None:
        """Undo j's correction, if any: back to the raw reading, y = g·y_c + c."""
        if self.corrected[j]:
            self._compose(j, -self.offset[j] / self.gain[j], 1.0 / self.gain[j])

    def _drop_guards(self, key: tuple[str, str]) -> None:
        self._guards = [g for g in self._guards if g.key != key]

    def _compose(
        self,
        j: int,
        offset: float,
        gain: float,
        velocity: float | None = None,
        position: float | None = None,
    ) -> None:
        """Apply a further correction y_c' = (y_c − offset)/gain on top of the current
        one, and move the banks' states into the new coordinates (``velocity``: the
        joint's velocity in them, when known better than the banks' transient;
        ``position``: the corrected reading now, which the banks' position state of j
        then takes, ``x1 ← 0·x1 + position``: right after a jump an observer has
        absorbed only part of it, and shifting its lagging state would leave that
        lag as a reversed jump in its innovation, whose transient winds up its
        velocity estimate and kicks the controller's damping)."""
        self.offset[j] += self.gain[j] * offset
        self.gain[j] *= gain
        if position is None:
            self._remap(j, 1.0 / gain, -offset / gain, velocity)
        else:
            self._remap(j, 0.0, position, velocity)
        done = abs(self.offset[j]) < _OFFSET_TOL and abs(self.gain[j] - 1.0) < _GAIN_TOL
        if done:
            self.offset[j], self.gain[j] = 0.0, 1.0
        self.corrected[j] = not done
        self.any_correction = bool(self.corrected.any())
        self.corrections += 1

    # -------------------------------------------------------------- actuator
    def _actuator(
        self,
        t: float,
        bank: int,
        key: tuple[str, str],
        j: int,
        magnitude: float | None,
        tested: bool = False,
        info: dict[str, Any] | None = None,
    ) -> None:
        if info is None:
            info = {"magnitude": magnitude}
        log = partial(self._event, t, key, bank)
        if self.brakes and not self.braked[j] and not tested and not self.accommodate[j]:
            # is the actuator still responding? Tested once f̂ and the loop have settled
            # (during the transient the loop's own reaction mimics a dead actuator)
            if j not in self._watch:
                self._watch[j] = (t + TOTAL_DELAY, key, bank, magnitude, t + self.guard_time)
                log(
                    f"pending: is the {key[1]} actuator still responding? (tested in "
                    f"{TOTAL_DELAY:g} s, before any compensation)",
                    **info,
                )
            return
        if self.response == "none":
            log("none (response: none)", **info)
        elif self.braked[j]:
            log(f"none: {key[1]} is braked already", **info)
        elif key in self._refused:
            log("none: this response was undone by the guard before")
        elif self.accommodate[j]:
            log("none: already compensated", **info)
        else:
            self.accommodate[j] = True
            self.any_accommodation = True
            self._guards.append(_Guard(key, j, t + self.guard_time, bank, baseline=-1.0))
            self._track[j] = 0.0  # warms up over the guard's first half (time constant T/4)
            log(self._accommodation.format(joint=key[1]), **info)

    # ------------------------------------------------------------ total failure
    def enable_brakes(self, lag: float | np.ndarray = 0.1) -> None:
        """Answer a total actuator failure with the joint's holding brake (task-space
        runs, where the IK re-solves the task without the joint; docs/task.md). The
        loop must then call :meth:`observe_actuation` every tick.

        Args:
            lag: Time constant [s] of the f̂ source's response to a fault, scalar or per
                joint (1/K for the momentum observer of gain K): the command is put
                through the same first-order lag before it is compared with f̂.
        """
        self.brakes = True
        self._monitor = ActuationMonitor(len(self.joint_names), self.dt, self.noise_floor, lag)
        #: joint → (next test, key, bank, magnitude, last test) of an actuator isolation
        #: whose total-failure test goes on (every TOTAL_DELAY until guard_time)
        self._watch: dict[int, tuple[float, tuple[str, str], int, float | None, float]] = {}
        self._verdict: dict[int, str] = {}  # joint → the last verdict logged

    def observe_actuation(
        self, tau_cmd: np.ndarray, fhat: np.ndarray, q_ref: np.ndarray, q_feedback: np.ndarray
    ) -> None:
        """Keep one tick's commanded torque (the one applied over the last step), the f̂
        estimate [N or N·m] and the tracking error q_ref − q_feedback [m or rad], all on
        the controller's side: the evidence the total-failure test reads
        (:class:`~anat_mj.ftc.total_failure.ActuationMonitor`)."""
        self._monitor.observe(tau_cmd, fhat, q_ref, q_feedback)

    def _watch_total(self, t: float) -> None:
        """Test the watched actuators whose test is due: brake one found totally failed
        (after undoing any f̂ compensation, useless on a dead actuator); after the first
        test a partial one gets the usual response, and the test is repeated every
        ``TOTAL_DELAY`` until ``guard_time`` after the actuator decision (a stuck
        actuator's error may grow only later, as the torque the task needs moves away
        from the one it is stuck at)."""
        for j, (due, key, bank, magnitude, last) in list(self._watch.items()):
            if t + 1e-12 < due:
                continue
            total, gain, spread, growth = self._monitor.test(j, magnitude)
            if total or t + TOTAL_DELAY > last + 1e-12:
                del self._watch[j]
            else:
                self._watch[j] = (t + TOTAL_DELAY, key, bank, magnitude, last)
            verdict = "total" if total else "partial"
            if self._verdict.get(j) == verdict:
                continue  # the same verdict again: nothing to do or log
            self._verdict[j] = verdict
            info = {"magnitude": magnitude, "identified": verdict, "actuation_gain": gain}
            info.update(command_std=spread, error_growth=growth)
            log = partial(self._event, t, key, bank)
            if self.response == "none":
                log("none (response: none)", **info)
                continue
            if not total:  # a partial fault: the usual response
                self._actuator(t, bank, key, j, magnitude, tested=True, info=info)
                continue
            if self.accommodate[j]:
                self.accommodate[j] = False
                self.any_accommodation = bool(self.accommodate.any())
                self._drop_guards(key)
            self.braked[j] = True
            self.brake_requests.append(j)
            log(
                f"total failure of the {key[1]} actuator (delivered/commanded torque gain "
                f"{gain:.3g}): {key[1]} braked and frozen in the IK, the other joints carry "
                "the task",
                **info,
            )

    # ----------------------------------------------------------------- guard
    def _check_guards(self, t: float, decisions: Sequence[Decision | None]) -> None:
        keep = []
        for g in self._guards:
            if g.key in self._refused:  # undone already (an earlier guard of the same fault)
                continue
            second_half = t + 1e-12 >= g.due - 0.5 * self.guard_time
            if g.key[0] == "sensor" and second_half:
                # the second half of the guard window: the fault's residuals must have
                # come back below threshold and stayed there
                decision = decisions[g.bank]
                column = self.banks[g.bank].signature[:, g.joint]
                if decision is not None and decision.alarms[column].any():
                    g.cleared = False
            if g.key[0] == "actuator" and g.baseline < 0 and second_half:
                g.baseline = float(self._track[g.joint])  # the error at mid-window
            if t + 1e-12 < g.due:
                keep.append(g)
                continue
            if g.key[0] == "actuator":
                # the fault's deflection takes a slow loop seconds to undo, so the error
                # need not be small yet; but a compensation that helps stops its growth,
                # while a wrong one (another joint's fault, or the wrong sign) adds to it
                floor = float(self.noise_floor[g.joint]) ** 2
                g.cleared = self._track[g.joint] <= _GROWTH * g.baseline + 4.0 * floor
            if not g.cleared:
                self._undo(t, g)
        self._guards = keep

    def _refuse(self, key: tuple[str, str]) -> None:
        self._refused.add(key)
        if key[0] == "sensor":
            self.raw_believed[self.index[key[1]]] = True

    def _undo(self, t: float, g: _Guard) -> None:
        self._refuse(g.key)
        j = g.joint
        if g.key[0] == "sensor":
            self._back_to_raw(j)
            why = (
                "its residuals were above threshold again between "
                f"{0.5 * self.guard_time:g} and {self.guard_time:g} s after it"
            )
        else:
            self.accommodate[j] = False
            self.any_accommodation = bool(self.accommodate.any())
            why = f"the tracking error of {g.key[1]} grew in the {self.guard_time:g} s after it"
        self._event(t, g.key, g.bank, f"guard: response undone ({why})")
