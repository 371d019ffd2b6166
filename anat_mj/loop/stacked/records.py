"""The per-tick records of a batch's worlds, every world's rows in one C call.

A single run's ``_Loop._record`` writes about a dozen rows per tick (the truth, the
readings, the reference, the feedback, the torque, f̂, β, and each bank's residuals,
thresholds and alarms) and compares the alarm pattern with the last tick's.
:class:`StackedRecords` binds those copies once as a :class:`RowCopies` table for every
world whose observers and detectors are all stacked (their arrays then stay the same
objects for the run), and compares the alarm patterns of a detector stack in one
operation; a world with an alarm change logs it through its own loop. Any other world
(a plug-in observer or detector) records through its own ``_record``. The rows are the
same bytes either way (``tests/test_batch.py``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from anat_mj.loop.stacked.copies import RowCopy, row_copies

__all__ = ["StackedRecords"]


class StackedRecords:
    """Tick k's record rows of every live world.

    Args:
        loops: The batch's ``_Loop`` objects, started, their stages stacked.
        plan: Per world, per bank: (observer stacked, detector stacked).
        detector_stacks: ``(worlds, bank, StackedDetectors)`` of the batch.
        live: (W,) bool, the live worlds (the batch updates it in place).
    """

    def __init__(
        self,
        loops: Sequence[Any],
        plan: Sequence[Sequence[tuple[bool, bool]]],
        detector_stacks: Sequence[tuple[list[int], int, Any]],
        live: np.ndarray,
    ) -> None:
        self.loops = list(loops)
        self.live = live
        self.times = np.zeros(len(loops))
        self.periods = np.array([loop.period for loop in loops])
        before, after, tabled = [], [], []
        for w, loop in enumerate(loops):
            if loop.task is not None or not all(a and b for a, b in plan[w]):
                continue  # task-space extras, or arrays that may change: its own _record
            try:
                copies = self._row_copies(w)
            except ValueError:  # a state vector that is not the joints' (a free body)
                continue
            before.extend(copies)
            after.append(RowCopy(loop.plant.truth.tau_act, loop.recorder.joint["tau_act"], w))
            tabled.append(w)
        self._before = row_copies(before, live) if before else None
        self._after = row_copies(after, live) if after else None
        if self._before is None or self._after is None:
            tabled = []  # no C library: every world records through its own loop
        #: the worlds recorded by the table, and the others
        self.tabled = tabled
        self.others = [w for w in range(len(loops)) if w not in set(tabled)]
        # one alarm comparison per detector stack, over its tabled worlds
        self._alarms = []
        for worlds, b, stack in detector_stacks:
            rows = np.array([w in tabled for w in worlds])
            if rows.any():
                alarms = stack.stack["alarms"]
                self._alarms.append((worlds, b, alarms, np.zeros_like(alarms), rows))

    def _row_copies(self, w: int) -> list[RowCopy]:
        loop = self.loops[w]
        rec, truth = loop.recorder, loop.plant.truth
        block = rec.joint
        outs = [bank.observer._output for bank in loop.banks] or loop._outs
        copies = [
            RowCopy(self.times[w : w + 1], rec.t, w),
            RowCopy(truth.q, block["q"], w),
            RowCopy(truth.qd, block["qd"], w),
            RowCopy(truth.y, block["y"], w),
            RowCopy(loop.ref.q, block["qref"], w),
            RowCopy(loop.q_feedback, block["qhat"], w),
            RowCopy(loop.tau, block["tau_cmd"], w),
            RowCopy(outs[loop.fhat_bank].fhat, block["fhat"], w),
        ]
        if truth.beta.size:
            copies.append(RowCopy(truth.beta, rec.fault, w))
        for b, bank in enumerate(loop.banks):
            sl = loop._slices[b]
            if sl.stop == sl.start:
                continue
            copies.append(RowCopy(outs[b].residuals, rec.residual[:, sl], w))
            copies.append(RowCopy(bank.detector.thresholds, rec.threshold[:, sl], w))
            copies.append(RowCopy(bank.detector.alarms, rec.alarm[:, sl], w))
        return copies

    def before_step(self, k: int, readings: Sequence[np.ndarray]) -> None:
        """Tick k's rows of every live world, before its physics step (what
        ``_Loop._record`` writes for the reading ``readings[w]``), and the alarms that
        rose at k."""
        loops, live = self.loops, self.live
        if self.tabled:
            np.multiply(self.periods, k, out=self.times)
            self._before(k)
            for w in self.tabled:
                if live[w]:
                    loops[w].recorder.rows = k + 1
            for worlds, b, alarms, prev, rows in self._alarms:
                changed = np.logical_or.reduce(alarms != prev, axis=1)
                changed &= rows
                for i in np.flatnonzero(changed):
                    if live[worlds[i]]:
                        self._log(loops[worlds[i]], k, b, alarms[i], prev[i])
        for w in self.others:
            if live[w]:
                loop = loops[w]
                t = k * loop.period
                loop._record(k, t, readings[w], loop._outs[0], loop._outs, loop._decisions)

    def _log(self, loop: Any, k: int, b: int, alarms: np.ndarray, prev: np.ndarray) -> None:
        rising = alarms & ~prev
        if rising.any():
            loop._log_alarms(k * loop.period, b, rising, loop._decisions[b])
        prev[:] = alarms

    def after_step(self, k: int) -> None:
        """Tick k's applied joint force of every live world (after its step): ``live``
        must then mark the worlds whose step succeeded."""
        if self.tabled:
            self._after(k)
        for w in self.others:
            if self.live[w]:
                loop = self.loops[w]
                loop.recorder.joint["tau_act"][k] = loop.plant.truth.tau_act
