"""Nominal-model evaluations of W worlds at once: (W, n) configurations in, stacks out.

Each stage that needs the nominal model per tick (an observer bank's q̈ and M z, a
sliding-mode controller's M(q) and h, the momentum observer's M and β) holds one
:class:`WorldEvaluator`: one scratch ``MjData`` of each world's *nominal* model (never
the plant's), evaluated by a chain of MuJoCo calls. M(q) comes from ``mj_crb`` (and
``mj_fullM``, or ``mj_factorM`` for a solve), h = C q̇ + G + D q̇ from ``mj_rne`` minus
``qfrc_passive``.

Every world's chain runs in one C call (``native_eval.c``) where the library is built,
else world by world through MuJoCo's Python bindings; the two are the same calls in the
same order, so the results are bit-identical (``tests/test_evaluate.py``).
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from anat_mj.native.compiled import WorldPointers, load_checked, world_pointers

__all__ = ["WorldEvaluator", "native_evaluations"]

_SOURCE = Path(__file__).with_name("native_eval.c")


class _Call(ctypes.Structure):
    """The C ``Call`` of native_eval.c: one call's worlds and arrays."""

    _fields_ = [
        ("count", ctypes.c_int),
        ("n", ctypes.c_int),
        ("worlds", ctypes.c_void_p),
        ("active", ctypes.c_void_p),
        ("a", ctypes.c_void_p * 6),
    ]


def native_evaluations() -> ctypes.CDLL | str:
    """The library of native_eval.c, or why there is none (a one-line reason)."""
    return load_checked(
        _SOURCE,
        "evaluate.py",
        anat_eval_world_size=("World", WorldPointers),
        anat_eval_call_size=("Call", _Call),
    )


def _address(shape: tuple[int, ...], a: np.ndarray) -> ctypes.c_void_p:
    """The array's address, checked to be a C-contiguous float64 stack of ``shape``
    (the C side reads and writes it as such)."""
    if a.dtype != np.float64 or a.shape != shape or not a.flags.c_contiguous:
        raise ValueError(
            f"WorldEvaluator: expected C-contiguous float64 arrays of shape {shape}, "
            f"got {a.dtype} {a.shape}" + ("" if a.flags.c_contiguous else " (not contiguous)")
        )
    return ctypes.c_void_p(a.ctypes.data)


class _Calls:
    """One C function's calls, kept by the identity of the arrays a stage hands in: a
    stage passes the same arrays every tick, so each is checked and the call's
    ``Call`` built once. A kept entry holds its arrays, so their ids cannot be reused
    while it is kept (at most ``size``: arrays made per call are checked each time)."""

    def __init__(self, fn: Any, worlds: Any, active: np.ndarray, n: int, *tail: np.ndarray):
        self.fn, self.worlds, self.active, self.n, self.tail = fn, worlds, active, n, tail
        self.fn.argtypes, self.fn.restype = [ctypes.c_void_p], None
        self._kept: dict[tuple[int, ...], tuple[tuple[np.ndarray, ...], Any, _Call]] = {}

    def __call__(self, shapes: tuple[tuple[int, ...], ...], *arrays: np.ndarray) -> None:
        key = tuple(map(id, arrays))
        hit = self._kept.get(key)
        if hit is None:
            call = _Call(len(self.worlds), self.n, ctypes.addressof(self.worlds))
            call.active = self.active.ctypes.data
            for i, (shape, a) in enumerate(zip(shapes, arrays, strict=True)):
                call.a[i] = _address(shape, a).value
            for i, a in enumerate(self.tail, start=len(arrays)):
                call.a[i] = a.ctypes.data
            if len(self._kept) >= 16:
                self._kept.clear()
            hit = self._kept[key] = (arrays, ctypes.addressof(call), call)
        self.fn(hit[1])


class WorldEvaluator:
    """Scratch evaluations of W worlds' nominal models.

    Parameters
    ----------
    models : sequence of mujoco.MjModel
        Each world's nominal model (one joint per DOF, ``nq == nv == n``).
    active : (W,) bool ndarray
        The worlds to evaluate, read at every call (the loop clears a world's flag
        when it ends); the rows of the others are left as they are.

    Notes
    -----
    Every output is a C-contiguous float64 stack owned by the caller: ``(W, n)`` rows,
    ``(W, n, n)`` for M. Units: q [m or rad], q̇ [m/s or rad/s], τ and h [N or N·m],
    q̈ [m/s² or rad/s²].
    """

    def __init__(self, models: Sequence[mujoco.MjModel], active: np.ndarray) -> None:
        self.models = list(models)
        self.datas = [mujoco.MjData(m) for m in self.models]
        W, n = len(self.models), self.models[0].nv
        if active.dtype != np.bool_ or active.shape != (W,):
            raise ValueError(f"WorldEvaluator.active: expected ({W},) bool, got {active!r}")
        self.W, self.n, self.active = W, n, active
        self._h = np.zeros((W, n))
        self._rhs = np.zeros((W, n))
        lib = native_evaluations()
        try:
            if not isinstance(lib, str):
                worlds = world_pointers(zip(self.models, self.datas, strict=True))
        except OSError:  # no pointer capture: the Python path, with the same bits
            lib = "mujoco_pointers unavailable"
        self.native = not isinstance(lib, str)
        if self.native:
            rows, mass = (W, n), (W, n, n)
            self._shapes = {"rows4": (rows,) * 4, "rows3": (rows,) * 3, "rows2": (rows,) * 2}
            self._shapes["dynamics"] = (rows, rows, mass, rows)
            self._worlds = worlds
            head = (worlds, active, n)
            self._accelerations = _Calls(lib.anat_accelerations, *head, self._h, self._rhs)
            self._mul_m = _Calls(lib.anat_mul_m, *head)
            self._dynamics = _Calls(lib.anat_dynamics, *head)
            self._bias_forces = _Calls(lib.anat_bias, *head)
        # MjData's array attributes build a new view on every access: keep them
        self._qpos = [d.qpos for d in self.datas]
        self._qvel = [d.qvel for d in self.datas]
        self._passive = [d.qfrc_passive for d in self.datas]

    def _live(self) -> list[int]:
        return np.flatnonzero(self.active).tolist()

    def _set_state(self, w: int, q: np.ndarray, qd: np.ndarray) -> None:
        m, d = self.models[w], self.datas[w]
        self._qpos[w][...] = q
        self._qvel[w][...] = qd
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)

    def _bias(self, w: int, h: np.ndarray) -> None:
        m, d = self.models[w], self.datas[w]
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, h)
        mujoco.mj_passive(m, d)
        h -= self._passive[w]  # qfrc_passive = −D q̇ (+ springs)

    def accelerations(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray, out: np.ndarray):
        """out ← M(q)⁻¹ (τ − C(q, q̇)q̇ − G(q) − D q̇); M(q) stays factorised for
        :meth:`mul_m` until the next call."""
        if self.native:
            self._accelerations(self._shapes["rows4"], q, qd, tau, out)
            return
        for w in self._live():
            m, d = self.models[w], self.datas[w]
            self._qpos[w][...] = q[w]
            self._qvel[w][...] = qd[w]
            for fn in (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_crb,
                       mujoco.mj_factorM, mujoco.mj_comVel):  # fmt: skip
                fn(m, d)
            mujoco.mj_rne(m, d, 0, self._h[w])
            mujoco.mj_passive(m, d)
            rhs = self._rhs[w]
            np.subtract(tau[w], self._h[w], out=rhs)
            rhs += self._passive[w]
            mujoco.mj_solveM(m, d, out[w].reshape(1, -1), rhs.reshape(1, -1))

    def mul_m(self, z: np.ndarray, out: np.ndarray) -> None:
        """out ← M(q) z at the configurations of the last :meth:`accelerations`."""
        if self.native:
            self._mul_m(self._shapes["rows2"], z, out)
            return
        for w in self._live():
            mujoco.mj_mulM(self.models[w], self.datas[w], out[w], z[w])

    def dynamics(self, q: np.ndarray, qd: np.ndarray, M: np.ndarray, h: np.ndarray) -> None:
        """M ← M(q) (W, n, n) and h ← C(q, q̇)q̇ + G(q) + D q̇ (W, n)."""
        if self.native:
            self._dynamics(self._shapes["dynamics"], q, qd, M, h)
            return
        for w in self._live():
            m, d = self.models[w], self.datas[w]
            self._set_state(w, q[w], qd[w])
            mujoco.mj_crb(m, d)
            mujoco.mj_fullM(m, d, M[w])
            self._bias(w, h[w])

    def bias_forces(self, q: np.ndarray, qd: np.ndarray, h: np.ndarray) -> None:
        """h ← C(q, q̇)q̇ + G(q) + D q̇ (W, n) [N or N·m]."""
        if self.native:
            self._bias_forces(self._shapes["rows3"], q, qd, h)
            return
        for w in self._live():
            self._set_state(w, q[w], qd[w])
            self._bias(w, h[w])
