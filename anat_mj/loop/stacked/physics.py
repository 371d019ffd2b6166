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
from anat_mj.plant.encoders import NOISE_BLOCK

__all__ = ["StackedPhysics"]


class _World(ctypes.Structure):
    """The C ``World``."""

    _fields_ = [("m", ctypes.c_void_p), ("d", ctypes.c_void_p)]


class _EncoderRows:
    """``Encoders.prepare`` and the row part of ``NativeWorld.prepare_sensors`` for the
    worlds whose sensor hook reads nothing per step but the encoder row and the step
    index (:attr:`NativeWorld.rows_only`), every such world in one C call.

    Stepped in lockstep from one start, those worlds read the same row of their own
    noise block at every step and refill their blocks at the same steps, so one
    counter stands for all of them. Each world's :class:`Encoders` object is told where
    its rows stand (:meth:`Encoders.advanced_to`) when it leaves the table: when it
    stops stepping, or at :meth:`close`.

    Args:
        plants: The batch's plants.
        stepped: (W,) bool, the worlds stepped in C (:attr:`StackedPhysics.native`).
        lib: The native_dynamics library.
    """

    def __init__(self, plants: Sequence[Any], stepped: np.ndarray, lib: ctypes.CDLL):
        from anat_mj.plant.native import C_K, C_ROW

        if (C_ROW, C_K) != (0, 1):  # the C function's layout
            raise RuntimeError(f"_EncoderRows: expected C_ROW, C_K = 0, 1, got {C_ROW}, {C_K}")
        first = next((p for w, p in enumerate(plants) if stepped[w] and p._native.rows_only), None)
        phase = None if first is None else self._phase(first)
        #: (W,) bool: the worlds whose rows this table writes (a world leaves on ending)
        self.on = np.array(
            [bool(stepped[w] and p._native.rows_only and self._phase(p) == phase)
             for w, p in enumerate(plants)]
        )  # fmt: skip
        self._encoders = [p._native._enc for p in plants]
        self._dt = None if first is None else first._dt
        self.next_row = None if first is None else first._native._enc.next_row
        self._k = None if first is None else first._native._enc._k
        controls = [p._native.control.ctypes.data if self.on[w] else None
                    for w, p in enumerate(plants)]  # fmt: skip
        self._controls = (ctypes.c_void_p * len(plants))(*controls)
        self._fresh = np.zeros(len(plants), bool)
        self._first = self._first_on()
        fn = lib.anat_encoder_rows
        fn.restype = None
        fn.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_longlong,
                       ctypes.c_longlong]  # fmt: skip
        self._call = fn

    @staticmethod
    def _phase(plant: Any) -> tuple[int, int, float, float]:
        enc = plant._native._enc
        return enc.next_row, enc._k, float(plant.data.time), plant._dt

    def advance(self, times: list[float], stepping: np.ndarray) -> None:
        """The rows of the step from the worlds' common time [s] (``times``, per world),
        for every world of the table that is ``stepping``; worlds that stopped are told
        first."""
        np.logical_and(self.on, stepping, out=self._fresh)
        if not np.array_equal(self._fresh, self.on):
            self._release(np.flatnonzero(self.on & ~self._fresh))
        if self._first is None:
            return
        if self.next_row == NOISE_BLOCK:
            for w in np.flatnonzero(self.on):
                self._encoders[w].refill()
            self.next_row = 0
        t1 = times[self._first] + self._dt
        self._k = round(t1 / self._dt)  # NativeWorld's k, from Plant._before_physics
        self._call(len(self.on), self._controls, self.on.ctypes.data, self.next_row, self._k)
        self.next_row += 1

    def _release(self, worlds: np.ndarray) -> None:
        for w in worlds:
            self._encoders[w].advanced_to(self._k, self.next_row)
            self.on[w] = False
            self._controls[w] = None
        self._first = self._first_on()

    def _first_on(self) -> int | None:
        """A world still in the table (whose time stands for all), or None."""
        on = np.flatnonzero(self.on)
        return int(on[0]) if on.size else None

    def close(self) -> None:
        """Tell every world still in the table where its encoder's rows stand."""
        self._release(np.flatnonzero(self.on))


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
        self._rows: _EncoderRows | None = None
        if not self.native.any():
            return
        copies = []
        for w, (p, tau) in enumerate(zip(self.plants, torques, strict=True)):
            if self.native[w]:
                copies += [RowCopy(tau, p._tau_cmd, w, False), RowCopy(tau, p._ctrl, w, False)]
        self._commands = row_copies(copies, self._stepping)
        rows = _EncoderRows(self.plants, self.native, lib)
        self._rows = rows if rows.on.any() else None
        #: per world, what prepares its step: all of it, or all but the table's rows
        self._prepare = [
            p._prepare_faults if self._rows is not None and self._rows.on[w] else p._before_physics
            for w, p in enumerate(self.plants)
        ]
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
        steps = stepping.tolist()
        if any(steps):
            self._commands()
            times = self._times.tolist()  # Python floats, as d.time reads
            prepare = self._prepare
            for w in live:
                if steps[w]:
                    prepare[w](times[w])
            if self._rows is not None:
                self._rows.advance(times, stepping)
            self._call(*self._args)
            times = self._times.tolist()
        for w in live:
            p = plants[w]
            try:
                if not steps[w]:
                    out.append((w, p.step(self._torques[w])))
                    continue
                if self._bad[w]:
                    p._check()  # raises, as Plant.step does
                out.append((w, p._after_step(times[w])))
            except SimulationDivergedError as exc:  # the loop decides what it means
                out.append((w, exc))
        return out

    def close(self) -> None:
        """After the last step: every plant's own state is whole again (the encoders
        whose rows a table advanced are told where they stand)."""
        if self._rows is not None:
            self._rows.close()
