"""The threshold detector: thresholds, persistence, signature isolation, identification.

Per tick, for residual k with threshold c_k:

- ``above_k = r_k > c_k``; a counter counts consecutive ticks above and resets on the
  first tick below; ``alarm_k`` holds while the counter covers ``persistence`` seconds
  (``ceil(persistence / dt)`` ticks; 0 s = no persistence).
- Isolation: the residuals that alarmed since the alarm episode began are OR-ed into a
  ``fired`` pattern; the first time it equals a column j of the observer's signature
  exactly, ``(observer.isolates, joint_j)`` is the episode's isolation, announced once
  (``Decision.new_isolation``). An episode ends (pattern cleared) on the first tick with
  no alarm active, and the next episode may isolate again, the same joint or another:
  nothing latches after the first isolation, so several faults in one run, or a fault
  that ends and comes back, are each isolated.
- Identification: for an actuator, an exponential average (time constant
  ``identification_tau``) of fhat_j since isolation; for a sensor, the peak of the
  fired residuals over their runs above threshold (a bias step b shows as |b| in the innovation).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np

from anat_mj.config.params import nonnegative
from anat_mj.errors import ScenarioError
from anat_mj.fdi.thresholds import load_calibration, resolve_thresholds
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.stages import Decision, Detector, ObserverOutput, ResidualSpec

__all__ = ["ThresholdDetector"]


class ThresholdDetector(Detector):
    """Fixed or calibrated thresholds with persistence and signature-table isolation.

    Args:
        threshold: One number for every residual, one per residual, or a map
            residual name → value (residual units). Exclusive with ``calibration``.
        calibration: Path of a calibration file (see :mod:`anat_mj.fdi.thresholds`).
        persistence: Time a residual must stay above its threshold before it alarms
            [s]. Default 0.02.
        startup: Residuals are ignored for ``t < startup`` [s] (observer convergence
            from its initial estimate). Default 0.
        identification_tau: Averaging time constant of the actuator magnitude [s].
            Default 0.2.
    """

    def __init__(
        self,
        *,
        threshold: float | Sequence[float] | Mapping[str, float] | None = None,
        calibration: str | Path | None = None,
        persistence: float = 0.02,
        startup: float = 0.0,
        identification_tau: float = 0.2,
    ) -> None:
        if (threshold is None) == (calibration is None):
            raise ScenarioError(
                "fdi: expected exactly one of 'threshold' or 'calibration', "
                f"got threshold={threshold!r}, calibration={calibration!r}"
            )
        self._threshold = threshold
        self._calibration = calibration
        self.persistence = nonnegative("fdi", "persistence", persistence, "s")
        self.startup = nonnegative("fdi", "startup", startup, "s")
        self.identification_tau = nonnegative("fdi", "identification_tau", identification_tau, "s")

    def reset(self, nominal: NominalStack | NominalModel, residuals: ResidualSpec) -> None:
        # the detector needs only the joints and the period: any nominal of one world
        # (a NominalModel, or a stand-in with n, joint_names and dt) runs it as W = 1
        self._one = not isinstance(nominal, NominalStack)
        names = residuals.names
        W, r = (1 if self._one else nominal.W), len(names)
        sig = residuals.signature
        if sig.shape != (r, nominal.n):
            raise ScenarioError(
                f"fdi: observer signature has shape {sig.shape}; expected ({r}, {nominal.n})"
            )
        if self._calibration is not None:
            thresholds = load_calibration(self._calibration, names)
        else:
            thresholds = resolve_thresholds(self._threshold, names)
        self.thresholds = np.tile(thresholds, (W, 1))  # (W, r)
        self.signature = sig
        self.target = residuals.isolates
        self.joint_names = tuple(nominal.joint_names)
        self.dt = float(nominal.dt)
        self.active = np.ones(1, bool) if self._one else nominal.active
        self.W = W
        self._need = max(1, math.ceil(self.persistence / self.dt - 1e-9))
        self._cells = W * r  # residuals of every world
        for key, dtype in self.state_fields.items():
            setattr(self, key, np.zeros((W, r), dtype))
        #: (W,) True while every counter, alarm, run peak, fired flag and peak of the
        #: world is zero: a tick with every residual at or below its threshold then
        #: changes nothing
        self._quiet = [True] * W
        #: (W,) quiet, past startup, nothing isolated or identified, no new isolation:
        #: the world's next tick all below its thresholds decides its idle decision
        self._calm = [False] * W
        self._episode_isolated = [False] * W
        self._new = [False] * W  # per world, in Python: read and set one world at a time
        self._all_below = np.zeros(W, bool)
        self._general = np.zeros(W, bool)
        #: Per world: the latest isolation (kept after its episode ends), its joint
        #: index and time [s], the identified magnitude, and the isolations so far.
        self.isolated: list[tuple[str, str] | None] = [None] * W
        self.isolated_index: list[int | None] = [None] * W
        self.isolation_time: list[float | None] = [None] * W
        self.magnitude: list[float | None] = [None] * W
        self.isolation_count = [0] * W
        self._kept_peak = [0.0] * W
        self._fired_idx: list[np.ndarray | None] = [None] * W
        self._ema_gain = 1.0 if self.identification_tau == 0 else self.dt / self.identification_tau
        # the decisions of a tick that changes nothing, handed out again (no allocation;
        # the loop reads them, never edits the list)
        self._idle = [Decision(self.alarms[w], None, None) for w in range(W)]
        self._last: list[Decision | None] = [None] * W  # each world's last other decision

    #: The per-tick (W, r) arrays, one value per world and residual (``_running``,
    #: ``_below`` and ``_tmp`` are scratch: no per-tick allocation).
    state_fields: ClassVar[dict[str, type]] = {
        "_count": np.int64,
        "_above": bool,
        "alarms": bool,
        "fired": bool,
        "_peak": float,
        "_run_peak": float,
        "_running": bool,
        "_below": bool,
        "_tmp": float,
    }

    def update(self, t: float, output: ObserverOutput) -> list[Decision]:
        if self._one:
            lifted = ObserverOutput(*(a[None] for a in (output.qhat, output.qdhat, output.fhat)),
                                    output.residuals[None])  # fmt: skip
            return self._update(t, lifted)[0]  # type: ignore[return-value]
        return self._update(t, output)

    def _update(self, t: float, output: ObserverOutput) -> list[Decision]:
        res = output.residuals
        self._new = [False] * self.W
        if t < self.startup:
            return [self._decision(w) for w in range(self.W)]
        # a world with every residual at or below its threshold (NaN is neither: it
        # takes the general path) changes nothing if it is calm, and otherwise only
        # ends its episode or identifies; the others take the general path
        np.less_equal(res, self.thresholds, out=self._below)
        W, calm = self.W, self._calm
        if np.count_nonzero(self._below) == self._cells:  # every world below
            if all(calm):
                return self._idle
            all_below = [True] * W
        elif W == 1:
            all_below = [False]
        else:
            np.logical_and.reduce(self._below, axis=1, out=self._all_below)
            all_below = self._all_below.tolist()
        active = self.active.tolist()
        busy = [w for w in range(W) if active[w] and not (all_below[w] and calm[w])]
        decisions = list(self._idle)
        general = []
        for w in busy:
            if not all_below[w]:
                general.append(w)
                continue
            if not self._quiet[w]:  # the episode ends: the next one may isolate anew
                self._identify(w, output)
                self._end_episode(w)
            elif self.target == "actuator" and self.isolated[w] is not None:
                self._identify(w, output)
            decisions[w] = self._decision(w)
        if general:
            some = len(general) < W
            if some:  # the general path's arithmetic is masked to these worlds
                self._general.fill(False)
                self._general[general] = True
            self._count_runs(res, some)
            for w in general:
                self._quiet[w] = False
                if not self._episode_isolated[w]:
                    self._isolate(w, t, res[w])
                self._identify(w, output)
                decisions[w] = self._decision(w)
        for w in busy:
            calm[w] = (
                self._quiet[w]
                and self.isolated[w] is None
                and self.magnitude[w] is None
                and not self._new[w]
            )
        return decisions

    def _count_runs(self, res: np.ndarray, some: bool) -> None:
        """Counters, alarms and run peaks of the general path's worlds (``some``: not
        every world; a no-op on the others: their state is zero, and stays so)."""
        above, count, run_peak, tmp = self._above, self._count, self._run_peak, self._tmp
        np.greater(res, self.thresholds, out=above)
        if some:
            above &= self._general[:, None]
        count += 1
        count *= above
        np.greater_equal(count, self._need, out=self.alarms)
        # peak of each residual's current run above threshold (a bias step peaks at once)
        np.greater(count, 1, out=self._running)
        run_peak *= self._running
        np.multiply(res, above, out=tmp)
        np.maximum(run_peak, tmp, out=run_peak)

    def _end_episode(self, w: int) -> None:
        for state in (self._count, self.alarms, self._run_peak, self.fired, self._peak):
            state[w] = 0
        self._episode_isolated[w] = False
        self._quiet[w] = True

    def _decision(self, w: int) -> Decision:
        isolated, magnitude, new = self.isolated[w], self.magnitude[w], self._new[w]
        if isolated is None and magnitude is None:
            return self._idle[w]
        last = self._last[w]  # a quiet isolated world decides the same tick after tick
        if (
            last is not None
            and last.isolated is isolated
            and last.magnitude == magnitude
            and last.new_isolation == new
        ):
            return last
        self._last[w] = decision = Decision(self.alarms[w], isolated, magnitude, new)
        return decision

    def _isolate(self, w: int, t: float, res: np.ndarray) -> None:
        alarms, fired, peak, tmp = self.alarms[w], self.fired[w], self._peak[w], self._tmp[w]
        if not alarms.any():
            fired[:] = False
            peak[:] = 0.0
            return
        fired |= alarms
        np.multiply(self._run_peak[w], fired, out=tmp)
        np.maximum(peak, tmp, out=peak)
        match = np.flatnonzero((self.signature == fired[:, None]).all(axis=0))
        if match.size == 1:
            j = int(match[0])
            isolated = (self.target, self.joint_names[j])
            if isolated != self.isolated[w]:  # another fault: its identification afresh
                self.magnitude[w] = None
                self._kept_peak[w] = 0.0
            elif self.magnitude[w] is not None and self.target == "sensor":
                self._kept_peak[w] = self.magnitude[w]  # the same fault again: its peak
            self.isolated[w] = isolated
            self.isolated_index[w] = j
            self.isolation_time[w] = t
            self.isolation_count[w] += 1
            self._episode_isolated[w] = True
            self._new[w] = True
            self._fired_idx[w] = np.flatnonzero(fired)  # fired is fixed for the episode

    def _identify(self, w: int, output: ObserverOutput) -> None:
        j = self.isolated_index[w]
        if j is None:
            return
        if self.target == "actuator":
            f = float(output.fhat[w, j])
            m = self.magnitude[w]
            self.magnitude[w] = f if m is None else m + self._ema_gain * (f - m)
        elif self._episode_isolated[w]:  # the peak of the episode; kept once it ends
            tmp, peak = self._tmp[w], self._peak[w]
            np.multiply(self._run_peak[w], self.fired[w], out=tmp)
            np.maximum(peak, tmp, out=peak)
            idx = self._fired_idx[w]
            self.magnitude[w] = max(self._kept_peak[w], float(peak.take(idx).max()))
