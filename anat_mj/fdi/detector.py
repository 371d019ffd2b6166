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
from anat_mj.loop.stacking import StackableState
from anat_mj.stages import Decision, Detector, ObserverOutput, ResidualSpec
from anat_mj.model.nominal import NominalModel


class ThresholdDetector(StackableState, Detector):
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

    def reset(self, nominal: NominalModel, residuals: ResidualSpec) -> None:
        names = residuals.names
        r = len(names)
        sig = residuals.signature
        if sig.shape != (r, nominal.n):
            raise ScenarioError(
                f"fdi: observer signature has shape {sig.shape}; expected ({r}, {nominal.n})"
            )
        if self._calibration is not None:
            self.thresholds = load_calibration(self._calibration, names)
        else:
            self.thresholds = resolve_thresholds(self._threshold, names)
        self.signature = sig
        self.target = residuals.isolates
        self.joint_names = nominal.joint_names
        self.dt = nominal.dt
        self._need = max(1, math.ceil(self.persistence / self.dt - 1e-9))
        self._fresh_state()
        # True while every counter, alarm, run peak, fired flag and peak is zero: a tick
        # with every residual at or below its threshold then changes nothing
        self._quiet = True
        self._fired_idx: np.ndarray | None = None
        #: The latest isolation (kept after its episode ends) and its joint index.
        self.isolated: tuple[str, str] | None = None
        self.isolated_index: int | None = None
        self.isolation_time: float | None = None
        self.magnitude: float | None = None
        self.isolation_count = 0
        self._kept_peak = 0.0
        self._episode_isolated = False
        self._new = False
        self._ema_gain = 1.0 if self.identification_tau == 0 else self.dt / self.identification_tau

    #: The per-tick arrays, one value per residual (``_running``, ``_below`` and
    #: ``_tmp`` are scratch: no per-tick allocation).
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

    def _state_size(self) -> int:
        return self.thresholds.shape[0]

    def _bound(self) -> None:
        # the decision of a tick that changes nothing, handed out again (no allocation)
        self._idle = Decision(self.alarms, None, None)

    def update(self, t: float, output: ObserverOutput) -> Decision:
        res = output.residuals
        self._new = False
        if t < self.startup:
            return self._decision()
        # fast path: all residuals at or below threshold (NaN is neither, so it takes
        # the general path). Residuals are >= 0, so the general path would write zeros
        # into every counter, alarm and run peak, and _isolate would clear fired/peak.
        np.less_equal(res, self.thresholds, out=self._below)
        if self._below.all():
            if not self._quiet:  # the episode ends: the next one may isolate anew
                self._identify(output)
                self._count.fill(0)
                self.alarms.fill(False)
                self._run_peak.fill(0.0)
                self.fired.fill(False)
                self._peak.fill(0.0)
                self._episode_isolated = False
                self._quiet = True
            elif self.target == "actuator" and self.isolated is not None:
                self._identify(output)
            return self._decision()
        self._quiet = False
        np.greater(res, self.thresholds, out=self._above)
        self._count += 1
        self._count *= self._above
        np.greater_equal(self._count, self._need, out=self.alarms)
        # peak of each residual's current run above threshold (a bias step peaks at once)
        np.greater(self._count, 1, out=self._running)
        self._run_peak *= self._running
        np.multiply(res, self._above, out=self._tmp)
        np.maximum(self._run_peak, self._tmp, out=self._run_peak)
        if not self._episode_isolated:
            self._isolate(t, res)
        self._identify(output)
        return self._decision()

    def _decision(self) -> Decision:
        if self.isolated is None and self.magnitude is None:
            return self._idle
        return Decision(self.alarms, self.isolated, self.magnitude, self._new)

    def _isolate(self, t: float, res: np.ndarray) -> None:
        if not self.alarms.any():
            self.fired[:] = False
            self._peak[:] = 0.0
            return
        self.fired |= self.alarms
        np.multiply(self._run_peak, self.fired, out=self._tmp)
        np.maximum(self._peak, self._tmp, out=self._peak)
        match = np.flatnonzero((self.signature == self.fired[:, None]).all(axis=0))
        if match.size == 1:
            j = int(match[0])
            isolated = (self.target, self.joint_names[j])
            if isolated != self.isolated:  # another fault: its identification starts afresh
                self.magnitude = None
                self._kept_peak = 0.0
            elif self.magnitude is not None and self.target == "sensor":
                self._kept_peak = self.magnitude  # the same fault again: keep its peak
            self.isolated = isolated
            self.isolated_index = j
            self.isolation_time = t
            self.isolation_count += 1
            self._episode_isolated = True
            self._new = True
            self._fired_idx = np.flatnonzero(self.fired)  # fired is fixed for the episode

    def _identify(self, output: ObserverOutput) -> None:
        j = self.isolated_index
        if j is None:
            return
        if self.target == "actuator":
            f = float(output.fhat[j])
            m = self.magnitude
            self.magnitude = f if m is None else m + self._ema_gain * (f - m)
        elif self._episode_isolated:  # the peak of the episode; kept once it ends
            np.multiply(self._run_peak, self.fired, out=self._tmp)
            np.maximum(self._peak, self._tmp, out=self._peak)
            self.magnitude = max(self._kept_peak, float(self._peak.take(self._fired_idx).max()))
