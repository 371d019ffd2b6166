"""Per-tick array copies of many worlds in one C call.

A batch's per-tick bookkeeping is dozens of small copies per world: each world's
readings, estimates and torques into its recorder's row, and each world's controller
input into the controller stack. From Python every copy is one numpy call (about half a
microsecond on arrays of five elements); :class:`RowCopies` binds them once, as a table
of (source, destination row, world), and ``native_dynamics.c``'s ``anat_copy_rows``
runs the whole table in one call. A copy is a copy: the results are the same bytes.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from anat_mj.loop.stacked.dynamics import native_dynamics
from anat_mj.stages import ControlInput

__all__ = [
    "BoundRows",
    "InputGather",
    "RowCopies",
    "RowCopy",
    "RowSelects",
    "input_arrays",
    "row_copies",
]


class _Copy(ctypes.Structure):
    """The C ``Copy``."""

    _fields_ = [
        ("src", ctypes.c_void_p),
        ("dst", ctypes.c_void_p),
        ("stride", ctypes.c_long),
        ("bytes", ctypes.c_long),
        ("world", ctypes.c_long),
        ("rows", ctypes.c_long),
    ]


class _Select(ctypes.Structure):
    """The C ``Select``."""

    _fields_ = [
        ("n", ctypes.c_long),
        ("ok", ctypes.c_void_p),
        ("a", ctypes.c_void_p),
        ("b", ctypes.c_void_p),
        ("out", ctypes.c_void_p),
        ("world", ctypes.c_long),
    ]


class RowCopy(NamedTuple):
    """One array copied, at every call, into a row of another.

    Attributes:
        src: The array read (contiguous; its bytes are copied whole).
        dst: For ``rows=True`` a (steps, ...) array whose row k is written at call k;
            otherwise the array written itself. Same dtype and row size as ``src``.
        world: The world it belongs to (skipped while that world is not live).
        rows: Whether ``dst`` is indexed by the call's row.
        ring: With ``rows``, a ring buffer: call k writes row k mod ``dst``'s rows.
    """

    src: np.ndarray
    dst: np.ndarray
    world: int
    rows: bool = True
    ring: bool = False


def _check(copy: RowCopy) -> tuple[int, int, int]:
    """(destination address, row stride, bytes) of a valid copy; ValueError otherwise."""
    src, dst = copy.src, copy.dst
    row = (dst[0] if dst.ndim > 1 else dst[:1]) if copy.rows else dst
    if src.dtype != dst.dtype or src.size != row.size or not src.flags.c_contiguous:
        raise ValueError(
            f"RowCopy: expected a contiguous {dst.dtype} source of {row.size} values, "
            f"got {src.dtype} {src.shape}"
        )
    if not row.flags.c_contiguous:
        raise ValueError(f"RowCopy: the destination row is not contiguous ({dst.strides})")
    stride = dst.strides[0] if copy.rows else 0
    return int(row.ctypes.data), stride, src.nbytes


class RowCopies:
    """A table of :class:`RowCopy`, run in one C call.

    Args:
        copies: The copies, run in this order. Their arrays are read and written at every
            call: they must outlive this object (it keeps references).
        live: (W,) bool, the worlds whose copies run (read at every call).
    """

    def __init__(self, copies: Sequence[RowCopy], live: np.ndarray) -> None:
        lib = native_dynamics()
        if lib is None or lib.anat_copy_size() != ctypes.sizeof(_Copy):
            raise OSError("native_dynamics is not built")
        if live.dtype != np.bool_ or live.ndim != 1:
            raise ValueError(f"live: expected (W,) bool, got {live.dtype} {live.shape}")
        table = (_Copy * len(copies))()
        for entry, copy in zip(table, copies, strict=True):
            if not 0 <= copy.world < live.shape[0]:
                raise ValueError(f"RowCopy: world {copy.world} outside 0..{live.shape[0] - 1}")
            dst, stride, size = _check(copy)
            entry.src, entry.dst = copy.src.ctypes.data, dst
            entry.stride, entry.bytes, entry.world = stride, size, copy.world
            entry.rows = copy.dst.shape[0] if copy.rows and copy.ring else 0
        self._fn = lib.anat_copy_rows
        self._fn.restype = None
        self._fn.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_long, ctypes.c_void_p]
        self._keep = (list(copies), live, table)
        self._count, self._live = len(copies), live.ctypes.data
        self._table = ctypes.addressof(table)

    def __call__(self, k: int = 0) -> None:
        """Run every live world's copies, at row k of the row-indexed destinations."""
        self._fn(self._count, self._table, k, self._live)


def row_copies(copies: Sequence[RowCopy], live: np.ndarray) -> RowCopies | None:
    """:class:`RowCopies` of ``copies``, or None without the C library."""
    try:
        return RowCopies(copies, live)
    except OSError:
        return None


def input_arrays(u: ControlInput) -> tuple[np.ndarray, ...]:
    """A controller input's per-tick arrays: q, q̇, f̂, the reference's q, q̇, q̈, and the
    accommodation flags."""
    ref = u.reference
    return (u.q, u.qd, u.fhat, ref.q, ref.qd, ref.qdd, u.accommodate)


class InputGather:
    """Each world's controller input into rows of stacked arrays, in one C call.

    A run's input holds the same arrays every tick (the loop's feedback, the
    reference, the observer's estimates); which arrays they are can change (a hold
    feeds its own velocities), so each call first checks that they are the ones the
    table was built for, and rebuilds it if not. Without the C library, the rows are
    copied by numpy.

    Args:
        stacks: The (W, n) destinations, in :func:`input_arrays` order.
        live: (W,) bool, the worlds whose rows are copied (read at every call).
    """

    def __init__(self, stacks: Sequence[np.ndarray], live: np.ndarray) -> None:
        self.stacks, self.live = list(stacks), live
        self._sources: list[tuple[np.ndarray, ...] | None] = [None] * live.shape[0]
        self._copies: RowCopies | None = None
        self._native = native_dynamics() is not None

    def run(self, inputs: Sequence[ControlInput | None]) -> None:
        """Copy every live world's input (None: a world that has ended)."""
        if self._native and not self._current(inputs):
            self._rebuild(inputs)
        if self._copies is not None:
            self._copies()
            return
        for w, u in enumerate(inputs):
            if u is not None:
                for stack, a in zip(self.stacks, input_arrays(u), strict=True):
                    stack[w] = a

    def _current(self, inputs: Sequence[ControlInput | None]) -> bool:
        """Whether the table reads the inputs' arrays (the same objects)."""
        if self._copies is None:
            return False
        sources = self._sources
        for w, u in enumerate(inputs):
            if u is None:
                continue
            s, ref = sources[w], u.reference
            if s is None or not (
                u.q is s[0] and u.qd is s[1] and u.fhat is s[2] and ref.q is s[3]
                and ref.qd is s[4] and ref.qdd is s[5] and u.accommodate is s[6]
            ):  # fmt: skip
                return False
        return True

    def _rebuild(self, inputs: Sequence[ControlInput | None]) -> None:
        copies = []
        for w, u in enumerate(inputs):
            if u is None:
                continue
            arrays = self._sources[w] = input_arrays(u)
            copies += [RowCopy(a, s[w], w, False) for a, s in zip(arrays, self.stacks, strict=True)]
        try:
            self._copies = RowCopies(copies, self.live)
        except (OSError, ValueError):  # an input that is not a plain row: numpy, for good
            self._copies, self._native = None, False


class BoundRows:
    """Per-world arrays copied into the rows of (W, ...) stacks at every call.

    :meth:`bind` names the lists of per-world arrays a caller passes every time (the
    loops' own arrays, the same objects every tick); a call with those very lists runs
    one C table, any other is copied by numpy.

    Args:
        stacks: The destinations, one (W, ...) array per source list.
        active: (W,) bool, the worlds whose rows are copied (read at every call).
    """

    def __init__(self, stacks: Sequence[np.ndarray], active: np.ndarray) -> None:
        self.stacks, self.active = list(stacks), active
        self._bound: tuple[tuple[Sequence[np.ndarray], ...], RowCopies] | None = None

    def bind(self, *sources: Sequence[np.ndarray]) -> None:
        """The source lists (one per stack) later calls will pass."""
        copies = [
            RowCopy(a, stack[w], w, False)
            for stack, arrays in zip(self.stacks, sources, strict=True)
            for w, a in enumerate(arrays)
        ]
        table = row_copies(copies, self.active)
        self._bound = None if table is None else (sources, table)

    def __call__(self, *sources: Sequence[np.ndarray]) -> None:
        """Copy each active world's arrays into its rows."""
        bound = self._bound
        if bound is not None and all(a is b for a, b in zip(sources, bound[0], strict=True)):
            bound[1]()
            return
        active = self.active
        for stack, arrays in zip(self.stacks, sources, strict=True):
            for w, a in enumerate(arrays):
                if active[w]:
                    stack[w] = a


class RowSelects:
    """``out ← where(ok, a, b)`` for many arrays in one C call (what
    ``np.copyto(out, b); np.copyto(out, a, where=ok)`` writes).

    Args:
        rows: Per entry ``(ok, a, b, out, world)``: an (n,) bool mask, two (n,) float64
            sources and the (n,) float64 destination, all contiguous; read and written
            at every call, so they must outlive this object.
        live: (W,) bool, the worlds whose entries run (read at every call).
    """

    def __init__(self, rows: Sequence[tuple[np.ndarray, ...]], live: np.ndarray) -> None:
        lib = native_dynamics()
        if lib is None or lib.anat_select_size() != ctypes.sizeof(_Select):
            raise OSError("native_dynamics is not built")
        table = (_Select * len(rows))()
        for entry, (ok, a, b, out, world) in zip(table, rows, strict=True):
            n = out.shape[0]
            for arr, dtype in ((ok, np.bool_), (a, np.float64), (b, np.float64), (out, np.float64)):
                if arr.dtype != dtype or arr.shape != (n,) or not arr.flags.c_contiguous:
                    raise ValueError(
                        f"RowSelects: expected ({n},) contiguous {np.dtype(dtype)}, "
                        f"got {arr.dtype} {arr.shape}"
                    )
            entry.n, entry.world = n, int(world)
            entry.ok, entry.a, entry.b, entry.out = (x.ctypes.data for x in (ok, a, b, out))
        self._fn = lib.anat_select
        self._fn.restype = None
        self._fn.argtypes = [ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p]
        self._keep = (list(rows), live, table)
        self._args = (len(rows), ctypes.addressof(table), live.ctypes.data)

    def __call__(self) -> None:
        """Run every live world's entries."""
        self._fn(*self._args)
