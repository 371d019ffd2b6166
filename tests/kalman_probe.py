"""A ``kalman`` observer that records what the tests of tests/test_kalman.py check:
each tick's normalised position innovation and NIS, and, for a few ticks, the ids of
everything reachable from its inputs (information separation)."""

from __future__ import annotations

import numpy as np
from stage_spies import reachable_ids

from anat_mj.observers.kalman import KalmanObserver

#: (T, W, n) normalised innovations e_j / √S_jj and (T, W) NIS, appended per update.
NU: list[np.ndarray] = []
NIS: list[np.ndarray] = []
#: Ids reachable from the observer and its inputs at the first ticks.
SEEN: list[set[int]] = []


def clear() -> None:
    for log in (NU, NIS, SEEN):
        log.clear()


class ProbeKalman(KalmanObserver):
    """KalmanObserver, logging ν and NIS after every update."""

    def update(self, t, y, tau):  # type: ignore[override]
        if len(SEEN) < 3:
            SEEN.append(reachable_ids([self, y, tau]))
        out = super().update(t, y, tau)
        NU.append(self.nu.copy())
        NIS.append(self.nis.copy())
        return out
