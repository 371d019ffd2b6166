"""The sine references of a batch's worlds, every world's sample in one C call.

The thesis scenarios' reference is one sine per joint (``reference: {type: sine}``),
which a run samples joint by joint in Python floats every tick
(``_Sines._sample_one``). :class:`StackedReferences` samples every such world's
reference in one call of ``native_dynamics.c``'s ``anat_sines``: the same IEEE
operations in the same order, with libm's ``sin`` and ``cos`` (the functions
``math.sin`` and ``math.cos`` call), so the samples are the same bits. Each of those
worlds' loops then holds a :class:`Presampled` trajectory, whose ``sample`` leaves the
reference as the batch wrote it. Other references are sampled by their own loops.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

import numpy as np

from anat_mj.loop.reference import Trajectory, _Sines
from anat_mj.loop.stacked.dynamics import native_dynamics
from anat_mj.stages import ReferenceSample

__all__ = ["Presampled", "StackedReferences"]


class _SinesRow(ctypes.Structure):
    """The C ``Sines``."""

    _fields_ = [
        ("n", ctypes.c_long),
        ("period", ctypes.c_double),
        ("omega0", ctypes.c_double),
        *((name, ctypes.c_void_p) for name in ("flat", "offset", "phase", "amp")),
        *((name, ctypes.c_void_p) for name in ("amp_omega", "amp_omega2", "q", "qd", "qdd")),
    ]


class Presampled(Trajectory):
    """A world's trajectory whose samples the batch writes before each tick.

    Args:
        original: The trajectory it stands for (its bounds are kept).
    """

    def __init__(self, original: Trajectory) -> None:
        self.original = original
        self.low, self.high = original.low, original.high

    def sample(self, t: float, out: ReferenceSample) -> ReferenceSample:
        """``out`` as the batch wrote it for time t [s]."""
        return out


class StackedReferences:
    """Tick k's sine references of every live world whose reference is one sine.

    Args:
        loops: The batch's started ``_Loop`` objects; the sampled ones get a
            :class:`Presampled` trajectory.
        live: (W,) bool, the live worlds (read at every call).
    """

    def __init__(self, loops: Sequence[Any], live: np.ndarray) -> None:
        self.live = live
        self._call = None
        lib = native_dynamics()
        if lib is None or lib.anat_sines_size() != ctypes.sizeof(_SinesRow):
            return
        rows = (_SinesRow * len(loops))()
        self._keep: list[Any] = [rows]
        sampled = []
        for w, loop in enumerate(loops):
            trajectory = loop.trajectory
            if type(trajectory) is not _Sines or not trajectory._single:
                continue
            self._bind(rows[w], trajectory, loop)
            loop.trajectory = Presampled(trajectory)
            sampled.append(w)
        if not sampled:
            return
        self._mask = np.zeros(len(loops), bool)
        self._mask[sampled] = True
        self._stepping = np.zeros(len(loops), bool)
        self._call = lib.anat_sines
        self._call.restype = None
        self._call.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p]
        self._args = (len(loops), ctypes.addressof(rows), self._stepping.ctypes.data)

    def _bind(self, row: _SinesRow, trajectory: _Sines, loop: Any) -> None:
        n = loop.ref.q.shape[0]
        flat = np.zeros(n, np.uint8)
        columns = np.zeros((5, n))  # offset, phase, amp, amp·ω, −amp·ω²
        for j, off in trajectory._const:
            flat[j] = 1
            columns[0, j] = off
        for j, off, ph, a, ao, ao2 in trajectory._joints:
            columns[:5, j] = off, ph, a, ao, ao2
        for name in ("q", "qd", "qdd"):
            arr = getattr(loop.ref, name)
            if arr.dtype != np.float64 or not arr.flags.c_contiguous or arr.shape != (n,):
                raise ValueError(f"reference {name}: expected ({n},) contiguous float64")
        self._keep += [flat, columns, loop.ref]
        row.n, row.period, row.omega0 = n, loop.period, trajectory._omega0
        row.flat = flat.ctypes.data
        row.offset, row.phase, row.amp, row.amp_omega, row.amp_omega2 = (
            columns[i].ctypes.data for i in range(5)
        )
        row.q, row.qd, row.qdd = (getattr(loop.ref, a).ctypes.data for a in ("q", "qd", "qdd"))

    def sample(self, k: int) -> None:
        """Every live sampled world's reference at tick k (time k · period)."""
        if self._call is None:
            return
        np.logical_and(self.live, self._mask, out=self._stepping)
        count, rows, stepping = self._args
        self._call(count, rows, k, stepping)
