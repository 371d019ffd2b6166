"""The nominal-model evaluations of a stack, every world in one C call.

Per world, a stacked observer bank evaluates its nominal model once per tick (q̈ at its
configuration, then M z for f̂) and a stacked sliding-mode controller once (M(q) and h).
Each is a chain of about nine MuJoCo calls; from Python that is one binding call per
MuJoCo function per world. ``native_dynamics.c`` runs the same chains, in the same
order, for all worlds in one call (bit-identical: ``tests/test_batch.py`` compares every
world with its run alone, which uses the Python chain). Without the C library
(:mod:`anat_mj.native.compiled`), the stacks keep their per-world Python calls.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.native.compiled import load_library

__all__ = ["WorldCalls", "native_dynamics"]

_SOURCE = Path(__file__).with_name("native_dynamics.c")


class _Eval(ctypes.Structure):
    """The C ``Eval``: one world's model, data and the arrays one call reads and writes."""

    _fields_ = [
        ("m", ctypes.c_void_p),
        ("d", ctypes.c_void_p),
        ("in1", ctypes.c_void_p),
        ("in2", ctypes.c_void_p),
        ("out1", ctypes.c_void_p),
        ("out2", ctypes.c_void_p),
        ("out3", ctypes.c_void_p),
    ]


def native_dynamics() -> ctypes.CDLL | None:
    """The library of batched evaluations, or None when it is off or did not build."""
    lib = load_library(_SOURCE, link_mujoco=True)
    if isinstance(lib, str):
        return None
    if lib.anat_eval_size() != ctypes.sizeof(_Eval):
        return None
    return lib


def _address(a: np.ndarray | None, n: int) -> int | None:
    if a is None:
        return None
    if a.dtype != np.float64 or not a.flags.c_contiguous or a.size != n:
        raise ValueError(f"expected {n} contiguous float64 values, got {a.dtype} {a.shape}")
    return int(a.ctypes.data)


class WorldCalls:
    """One C function of ``native_dynamics.c`` bound to W worlds' arrays.

    Args:
        function: ``"accelerations"``, ``"mul_m"`` or ``"dynamics"``.
        rows: Per world ``(model, data, in1, in2, out1, out2, out3)``: the MjModel and
            MjData, then the arrays the C ``Eval`` documents (None where unused). They
            are read and written in place at every call: they must outlive this object.
        active: (W,) bool, the worlds to evaluate (read at every call).
    """

    def __init__(
        self,
        function: str,
        rows: Sequence[tuple[Any, ...]],
        active: np.ndarray,
    ) -> None:
        lib = native_dynamics()
        if lib is None:
            raise OSError("native_dynamics is not built")
        if active.dtype != np.bool_ or active.shape != (len(rows),):
            raise ValueError(f"active: expected ({len(rows)},) bool, got {active.dtype}")
        self._fn = getattr(lib, f"anat_{function}")
        self._fn.restype = None
        evals = (_Eval * len(rows))()
        for e, (m, d, *arrays) in zip(evals, rows, strict=True):
            n = m.nv
            sizes = (n, n, n * n if function == "dynamics" else n, n, n)
            e.m, e.d = m._address, d._address
            e.in1, e.in2, e.out1, e.out2, e.out3 = (
                _address(a, size) for a, size in zip(arrays, sizes, strict=True)
            )
        self._keep = (rows, active)  # the arrays the C side points into
        self._args = (ctypes.c_int(len(rows)), evals, ctypes.c_void_p(active.ctypes.data))

    def __call__(self) -> None:
        self._fn(*self._args)
