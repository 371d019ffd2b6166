"""The physics step of a batch's worlds, every world's MuJoCo step in one C call.

``Plant.step`` is, per world, a copy of the command into ``ctrl``, the preparation of
what MuJoCo's hooks read (the faults' profiles and the encoders' draws, in Python),
``mj_step2`` and ``mj_step1``, the instability check and the truth's update. For the
worlds whose plant allows it (:attr:`Plant.steps_in_batch`: one physics step per
control period and the hooks in C), :class:`StackedPhysics` runs the same sequence
with the copies and the MuJoCo calls of all worlds in one C call each
(``native_dynamics.c``); the preparation and the truth stay the plant's own Python.
Each world's MjData goes through the same calls in the same order, so the states are
bit-identical (``tests/test_batch.py``). A world whose step raised an instability
warning takes the plant's own check, which raises as ``Plant.step`` does.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

import numpy as np

from anat_mj.errors import SimulationDivergedError
from anat_mj.loop.stacked.copies import RowCopy, row_copies
from anat_mj.loop.stacked.dynamics import native_dynamics

__all__ = ["StackedPhysics"]


class _World(ctypes.Structure):
    """The C ``World``."""

    _fields_ = [("m", ctypes.c_void_p), ("d", ctypes.c_void_p)]


class StackedPhysics:
    """One physics step of every live world in lockstep.

    Args:
        plants: One entered, reset :class:`~anat_mj.plant.Plant` per world.
        torques: Per world, the (n,) command array the plant is stepped with (read at
            every step).
        live: (W,) bool, the worlds to step (read at every step).
    """

    def __init__(self, plants: Sequence[Any], torques: Sequence[np.ndarray], live: np.ndarray):
        self.plants = list(plants)
        self.live = live
        lib = native_dynamics()
        batched = lib is not None and lib.anat_world_size() == ctypes.sizeof(_World)
        #: worlds stepped in C, the others by their own Plant.step
        self.native = np.array([batched and p.steps_in_batch for p in self.plants], dtype=bool)
        self._stepping = np.zeros(len(self.plants), bool)
        self._bad = np.zeros(len(self.plants), np.uint8)
        #: each world's simulation time [s], as MuJoCo's data holds it after its step
        self._times = np.array([p.data.time for p in self.plants])
        self._torques = list(torques)
        if not self.native.any():
            return
        copies = []
        for w, (p, tau) in enumerate(zip(self.plants, torques, strict=True)):
            if self.native[w]:
                copies += [RowCopy(tau, p._tau_cmd, w, False), RowCopy(tau, p._ctrl, w, False)]
        self._commands = row_copies(copies, self._stepping)
        worlds = (_World * len(self.plants))()
        for entry, p in zip(worlds, self.plants, strict=True):
            entry.m, entry.d = p.model._address, p.data._address
        fn = lib.anat_physics  # type: ignore[union-attr]
        fn.restype = None
        self._call = fn
        self._args = (
            ctypes.c_int(len(self.plants)),
            worlds,
            ctypes.c_void_p(self._stepping.ctypes.data),
            ctypes.c_void_p(self._bad.ctypes.data),
            ctypes.c_void_p(self._times.ctypes.data),
        )

    def step(self, live: Sequence[int]) -> list[tuple[int, np.ndarray | SimulationDivergedError]]:
        """Step every world in ``live`` by one control period.

        Returns:
            Per world of ``live``, in order: its readings (a copy), or the exception its
            plant raised (``SimulationDivergedError``).
        """
        plants, stepping = self.plants, self._stepping
        out: list[tuple[int, np.ndarray | SimulationDivergedError]] = []
        np.logical_and(self.live, self.native, out=stepping)
        if stepping.any():
            self._commands()
            times = self._times.tolist()  # Python floats, as d.time reads
            for w in live:
                if stepping[w]:
                    plants[w]._before_physics(times[w])
            self._call(*self._args)
            times = self._times.tolist()
        for w in live:
            p = plants[w]
            try:
                if not stepping[w]:
                    out.append((w, p.step(self._torques[w])))
                    continue
                if self._bad[w]:
                    p._check()  # raises, as Plant.step does
                out.append((w, p._after_step(times[w])))
            except SimulationDivergedError as exc:  # the loop decides what it means
                out.append((w, exc))
        return out
