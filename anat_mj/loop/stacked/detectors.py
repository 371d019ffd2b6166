"""The threshold detectors of a batch's worlds as one stack (anat_mj.loop.stacked)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from anat_mj.fdi.detector import ThresholdDetector
from anat_mj.loop.stacked.copies import RowCopy, row_copies
from anat_mj.stages import Decision

__all__ = ["StackedDetectors", "stackable_detectors"]


def stackable_detectors(detectors: Sequence[object]) -> bool:
    """Whether one detector per world can run as :class:`StackedDetectors`."""
    if len(detectors) < 2 or not all(type(d) is ThresholdDetector for d in detectors):
        return False
    shapes = {d.thresholds.shape for d in detectors}  # type: ignore[attr-defined]
    return len(shapes) == 1


class StackedDetectors:
    """W worlds' threshold detectors, their counters and peaks in one (W, r) stack.

    ThresholdDetector.update's element-wise arithmetic (counters, alarms, run peaks)
    runs once for every world: it leaves a quiet detector (all state zero, every
    residual at or below its threshold) and one before its startup unchanged, so
    nothing is masked. What is per world stays per world: the isolation before an
    episode is isolated, the identification, the end of an episode.

    Args:
        detectors: One reset :class:`ThresholdDetector` per world.
    """

    def __init__(self, detectors: Sequence[ThresholdDetector]) -> None:
        self.detectors = list(detectors)
        self.thresholds = np.stack([d.thresholds for d in self.detectors])
        W, r = self.thresholds.shape
        self.stack = state = self.detectors[0].state_arrays(W)
        for w, det in enumerate(self.detectors):
            det._bind({key: arr[w] for key, arr in state.items()})
        self.need = np.array([[d._need] for d in self.detectors])
        self.residuals = np.zeros((W, r))
        self._below = np.zeros((W, r), bool)
        self._all_below = np.zeros(W, bool)
        self._general = np.zeros(W, bool)
        self.active = np.ones(W, bool)  # also read by the C gather
        self._calm = np.zeros(W, bool)
        self._skip = np.zeros(W, bool)
        self._idle = [d._idle for d in self.detectors]
        self._bound: tuple | None = None

    def bind(self, outputs: Sequence) -> None:
        """The per-world outputs every :meth:`update` receives (this list object,
        holding outputs whose residual arrays stay the same): the residuals are then
        gathered into the stack in one C call."""
        res = self.residuals
        copies = [RowCopy(out.residuals, res[w], w, False) for w, out in enumerate(outputs)]
        table = row_copies(copies, self.active)
        self._bound = None if table is None else (outputs, [o.residuals for o in outputs], table)

    def freeze(self, w: int) -> None:
        """World w has ended: its detector is no longer updated."""
        self.active[w] = False
        self._calm[w] = False

    def update(self, t: float, outputs: Sequence) -> list[Decision | None]:
        """Each active world's decision at t [s], as its detector's ``update`` gives it
        (None for a world that has ended)."""
        res, st, active = self.residuals, self.stack, self.active
        bound = self._bound
        if (
            bound is not None
            and outputs is bound[0]
            and all(o.residuals is r for o, r in zip(outputs, bound[1], strict=True))
        ):
            bound[2]()
        else:
            for w, out in enumerate(outputs):
                res[w] = out.residuals
        np.less_equal(res, self.thresholds, out=self._below)
        np.logical_and.reduce(self._below, axis=1, out=self._all_below)
        general = self._general
        general.fill(False)
        # a calm detector below its thresholds changes nothing and decides its idle
        # decision: ThresholdDetector.update's quiet branch, every such world at once
        np.logical_and(self._all_below, self._calm, out=self._skip)
        decisions: list[Decision | None] = list(self._idle)
        busy = np.flatnonzero(~self._skip)
        for w in busy:
            det = self.detectors[w]
            if not active[w]:
                decisions[w] = None
                continue
            det._new = False
            if t < det.startup:
                decisions[w] = det._decision()
            elif not self._all_below[w]:
                general[w] = True
            elif det._quiet:  # nothing changes but an isolated actuator's magnitude
                if det.target == "actuator" and det.isolated is not None:
                    det._identify(outputs[w])
                decisions[w] = det._decision()
            else:  # the episode ends: the detector's own bookkeeping, state zeroed
                decisions[w] = det.update(t, outputs[w])
        if not general.any():
            self._recalm(t, busy)
            return decisions
        # ThresholdDetector.update's general path over the stack (no-op on the others)
        above, count, run_peak, tmp = st["_above"], st["_count"], st["_run_peak"], st["_tmp"]
        np.greater(res, self.thresholds, out=above)
        above &= general[:, None]
        count += 1
        count *= above
        np.greater_equal(count, self.need, out=st["alarms"])
        np.greater(count, 1, out=st["_running"])
        run_peak *= st["_running"]
        np.multiply(res, above, out=tmp)
        np.maximum(run_peak, tmp, out=run_peak)
        for w in np.flatnonzero(general):
            det = self.detectors[w]
            det._quiet = False
            if not det._episode_isolated:
                det._isolate(t, res[w])
            det._identify(outputs[w])
            decisions[w] = det._decision()
        self._recalm(t, busy)
        return decisions

    def _recalm(self, t: float, worlds: np.ndarray) -> None:
        """Whether each world just updated is calm: past its startup, quiet, nothing
        isolated or identified, no new isolation (its next all-below tick then changes
        nothing and decides ``_idle``)."""
        calm, active = self._calm, self.active
        for w in worlds:
            det = self.detectors[w]
            calm[w] = (
                active[w]
                and t >= det.startup
                and det._quiet
                and det.isolated is None
                and det.magnitude is None
                and not det._new
            )
