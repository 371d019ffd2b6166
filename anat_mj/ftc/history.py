"""The raw readings of the last ticks, kept for the sensor-fault identification.

One ring of W worlds' readings, written once per tick for every world at once by the
loop (a single run's supervisor keeps a ring of one world and writes it itself).
"""

from __future__ import annotations

import numpy as np

__all__ = ["ReadingHistory"]


class ReadingHistory:
    """The last ``size`` ticks of W worlds' raw readings.

    Args:
        size: Ticks kept.
        worlds, n: Worlds and joints.

    Attributes:
        ring: (size, W, n); row ``k % size`` holds tick k's readings [m or rad].
        k: Ticks pushed so far (the absolute tick of the next push).
    """

    def __init__(self, size: int, worlds: int, n: int) -> None:
        self.size = int(size)
        self.ring = np.zeros((self.size, worlds, n))
        self.k = 0

    def push(self, y: np.ndarray) -> None:
        """Keep one tick's readings: (W, n), or (n,) for one world."""
        self.ring[self.k % self.size] = y
        self.k += 1

    def window(self, world: int, start: int) -> tuple[np.ndarray, int]:
        """One world's readings from absolute tick ``start`` (or the oldest kept) to
        now, (m, n), and the absolute tick of their first row."""
        start = max(start, self.k - self.size, 0)
        return self.ring[np.arange(start, self.k) % self.size, world], start
