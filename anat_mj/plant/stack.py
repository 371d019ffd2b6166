"""One control period of W plants stepped together: every world's MuJoCo step in one
C call.

``Plant.step`` is, per world, the command copied into ``ctrl``, the preparation of what
MuJoCo's hooks read (the faults' profiles and the encoders' draws, in Python),
``mj_step2`` and ``mj_step1``, the instability check and the truth's update. For the
plants that allow it (:attr:`Plant.steps_in_batch`: one physics step per control period
and the hooks in C), :class:`PlantStack` runs the same sequence with the command copies
and the MuJoCo calls of all worlds in one C call each (``native_step.c``); the
preparation and the truth stay each plant's own Python. Each world's MjData goes
through the same calls in the same order, so the states are bit-identical
(``tests/test_batch.py``). The other plants step by ``Plant.step``.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from anat_mj.errors import SimulationDivergedError
from anat_mj.native.compiled import WorldPointers, load_checked, world_pointers
from anat_mj.plant.plant import Plant

__all__ = ["PlantStack", "native_physics"]

_SOURCE = Path(__file__).with_name("native_step.c")


class _Stack(ctypes.Structure):
    """The C ``Stack`` of native_step.c: the worlds and the stacks of one PlantStack."""

    _fields_ = [
        ("count", ctypes.c_int),
        ("n", ctypes.c_int),
        ("ctrl_adr", ctypes.c_int),
        ("adr", ctypes.c_int),
        *((name, ctypes.c_void_p) for name in ("worlds", "live", "tau", "y", "bad", "times")),
        *((name, ctypes.c_void_p) for name in ("q", "qd", "tau_act")),
    ]


def native_physics() -> ctypes.CDLL | str:
    """The library of native_step.c, or why there is none (a one-line reason)."""
    return load_checked(
        _SOURCE,
        "stack.py",
        anat_step_world_size=("World", WorldPointers),
        anat_step_stack_size=("Stack", _Stack),
    )


class PlantStack:
    """W entered, reset plants, stepped one control period at a time.

    Parameters
    ----------
    plants : sequence of Plant
        One per world.
    tau : (W, n) ndarray
        The commands [N or N·m], read at every step; each plant's ``truth.tau_cmd``
        becomes its row.
    y : (W, n) ndarray
        Where each step leaves each world's encoder readings [m or rad].
    live : (W,) bool ndarray
        The worlds to step, read at every step.

    Attributes
    ----------
    q, qd, tau_act : (W, n) ndarray
        Each world's true positions [m or rad] and velocities [m/s or rad/s] after its
        last step, and the joint force its actuators applied over it [N or N·m] (truth
        side: for the recorder only).
    """

    def __init__(
        self, plants: Sequence[Plant], tau: np.ndarray, y: np.ndarray, live: np.ndarray
    ) -> None:
        self.plants, self.tau, self.y, self.live = list(plants), tau, y, live
        W = len(self.plants)
        for w, plant in enumerate(self.plants):
            plant.share_command(tau[w])
        self.q = np.stack([p.truth.q for p in self.plants])
        self.qd = np.stack([p.truth.qd for p in self.plants])
        self.tau_act = np.stack([p.truth.tau_act for p in self.plants])
        self._times = np.array([p.time for p in self.plants])
        self._bad = np.zeros(W, np.uint8)
        self._stepping = np.zeros(W, bool)
        lib = native_physics()
        lib = None if isinstance(lib, str) else lib
        first = self.plants[0]
        same = all(
            (p.command_address, p.encoder_address) == (first.command_address, first.encoder_address)
            for p in self.plants
        )
        #: (W,) bool: the worlds stepped in C, the others by Plant.step
        self.native = np.array([lib is not None and same and p.steps_in_batch for p in plants])
        self.native_list = self.native.tolist()
        self._all_native = False
        if not self.native.any():
            return
        try:
            worlds = world_pointers((p.model, p.data) for p in self.plants)
        except OSError:  # no pointer capture: every plant steps by Plant.step
            self.native[:] = False
            self.native_list = self.native.tolist()
            return
        self._worlds = worlds
        #: every plant in C: the C side reads the loop's live flags themselves
        self._all_native = bool(self.native.all())
        flags = self.live if self._all_native else self._stepping
        data = {k: a.ctypes.data for k, a in (("live", flags), ("tau", tau), ("y", y),
                ("bad", self._bad), ("times", self._times), ("q", self.q), ("qd", self.qd),
                ("tau_act", self.tau_act))}  # fmt: skip
        self._stack = _Stack(W, tau.shape[1], first.command_address, first.encoder_address,
                             ctypes.addressof(worlds), **data)  # fmt: skip
        for fn in (lib.anat_commands, lib.anat_physics):
            fn.argtypes, fn.restype = [ctypes.c_void_p], None
        self._commands, self._physics = lib.anat_commands, lib.anat_physics
        self._arg = ctypes.addressof(self._stack)

    def step(self, live: Sequence[int]) -> dict[int, SimulationDivergedError]:
        """One control period of every world in ``live``; their readings in ``y``.

        Returns
        -------
        dict
            The worlds whose plant diverged, with the exception it raised.
        """
        plants, diverged = self.plants, {}
        if self._all_native:
            in_c = self.native_list
        else:
            np.logical_and(self.live, self.native, out=self._stepping)
            in_c = self._stepping.tolist()
        if any(in_c):
            self._commands(self._arg)
            times = self._times.tolist()  # Python floats, as d.time reads
            for w in live:
                if in_c[w]:
                    plants[w].prepare_step(times[w])
            self._physics(self._arg)
            times, bad = self._times.tolist(), self._bad.tolist()
        for w in live:
            try:
                if in_c[w]:
                    plants[w].finish_step(times[w], bad[w])
                else:
                    self.y[w] = plants[w].step(self.tau[w])
                    truth = plants[w].truth
                    self.q[w], self.qd[w], self.tau_act[w] = truth.q, truth.qd, truth.tau_act
            except SimulationDivergedError as exc:
                diverged[w] = exc
        return diverged
