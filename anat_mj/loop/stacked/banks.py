"""The observer banks of a batch's worlds as one stack (anat_mj.loop.stacked)."""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from anat_mj.loop.stacked.copies import BoundRows, RowCopies, RowCopy, row_copies
from anat_mj.loop.stacked.dynamics import WorldCalls, native_dynamics
from anat_mj.observers.bank import BankObserver, clip_ufunc, world_state

__all__ = ["StackedBank", "stackable_banks"]


def stackable_banks(observers: Sequence[object]) -> bool:
    """Whether one bank per world can be advanced as one :class:`StackedBank`."""
    if len(observers) < 2 or not all(isinstance(o, BankObserver) for o in observers):
        return False
    key = observers[0].stack_key()  # type: ignore[attr-defined]
    return all(o.stack_key() == key for o in observers[1:])  # type: ignore[attr-defined]


class StackedBank:
    """W worlds' banks of one kind, advanced in one update.

    Args:
        banks: One reset :class:`BankObserver` per world (:func:`stackable_banks`).
            Their state moves into the stack; each keeps views of its slice.
    """

    def __init__(self, banks: Sequence[BankObserver]) -> None:
        self.banks = list(banks)
        first = self.banks[0]
        W, B = len(self.banks), first.B
        self.W, self.B, self.n = W, B, first.n
        state = first.state_arrays(W)
        for w, bank in enumerate(self.banks):
            bank._bind(world_state(state, w))
        # a stand-in of the law over the whole stack: its methods run on (W, B, n)
        self.stack = stack = copy.copy(first)
        stack._state = None
        stack._bind(state)
        for name, axis in type(first).stacked_gains.items():
            setattr(stack, name, np.stack([getattr(b, name) for b in self.banks], axis=axis))
        self.Y = np.zeros((W, 1, self.n))  # the readings, broadcast over each world's bank
        self.tau = np.zeros((W, self.n))
        self._x1_own = stack.x1.reshape(W, -1)[:, :: self.n + 1] if B > 1 else None
        self._wtmp2 = np.zeros((2, W, B, self.n))
        self._w2 = first._w2[:, None]  # (2, 1, B, n): the fusion weights, every world
        self.active = np.ones(W, bool)  # also read by the C evaluations
        self._accelerations, self._mul_m = self._native_calls()
        self._inputs = BoundRows([self.Y[:, 0], self.tau], self.active)
        self._configure = self._configuration_copies()

    def _configuration_copies(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, RowCopies] | None:
        """STW banks with one evaluation per world, evaluated in C: the clipped readings
        (every world in one clip) and their copies into each evaluator's qpos."""
        banks = self.banks
        if self._accelerations is None or not all(b.model_at_measurement for b in banks):
            return None
        lo = np.stack([b._lo for b in banks])
        hi = np.stack([b._hi for b in banks])
        cfg = np.zeros_like(lo)
        table = row_copies(
            [RowCopy(cfg[w], b._eval.qpos, w, False) for w, b in enumerate(banks)], self.active
        )
        return None if table is None else (lo, hi, cfg, table)

    def bind(self, readings: Sequence[np.ndarray], torques: Sequence[np.ndarray]) -> None:
        """The per-world reading and torque lists every :meth:`update` receives (these
        list objects, holding the same arrays every tick): they are then gathered into
        the stack in one C call."""
        self._inputs.bind(readings, torques)

    def _native_calls(self) -> tuple[WorldCalls | None, WorldCalls | None]:
        """Every world's shared model evaluation (q̈, then M z) as one C call each, where
        the banks have one evaluation per world and the library is built."""
        if not all(b._single for b in self.banks) or native_dynamics() is None:
            return None, None
        stack, banks = self.stack, self.banks
        acc = [(b._eval.m, b._eval.d, b.qdhat, self.tau[w], b.acc.reshape(-1),
                b._eval._h, b._eval._rhs, ) for w, b in enumerate(banks)]  # fmt: skip
        zf = stack.z[:, 0] if self.B == 1 else stack._fused[1]
        mul = [(b._eval.m, b._eval.d, zf[w], None, b.fhat, None, None) for w, b in enumerate(banks)]
        return WorldCalls("accelerations", acc, self.active), WorldCalls("mul_m", mul, self.active)

    def freeze(self, w: int) -> None:
        """World w has ended: its state is zeroed and no longer advanced per world (the
        stacked arithmetic on its zeros stays finite)."""
        self.active[w] = False
        stack = self.stack
        for arr in (stack._X, stack._D, stack._fused):
            arr[:, w] = 0.0
        for arr in (stack.e, stack._abs_e, stack.acc, self.Y, self.tau):
            arr[w] = 0.0

    def update(self, readings: Sequence[np.ndarray], torques: Sequence[np.ndarray]) -> None:
        """Advance every world by one control period; each bank's output (its
        ``_output``, views of the stack) then holds the world's estimates.

        Args:
            readings: W (n,) corrected readings [m or rad].
            torques: W (n,) commanded torques of the last period [N or N·m].
        """
        Y, stack, banks, active = self.Y, self.stack, self.banks, self.active
        self._inputs(readings, torques)
        stack._innovation(Y)
        if self.B == 1:
            np.copyto(stack.residuals, stack._abs_e[:, 0])
        else:
            np.maximum.reduce(stack._abs_e, axis=2, out=stack.residuals)  # each member's worst
        if self._configure is not None:
            lo, hi, cfg, table = self._configure
            clip_ufunc(Y[:, 0], lo, hi, out=cfg)  # _single_configuration, every world
            table()
            self._accelerations()  # type: ignore[misc]
        elif self._accelerations is not None:
            for w, bank in enumerate(banks):
                if active[w]:
                    bank._single_configuration(Y[w, 0])
            self._accelerations()
        else:
            for w, bank in enumerate(banks):
                if active[w]:
                    bank._model(Y[w, 0], self.tau[w])
        for i in range(stack.substeps):
            if i:
                stack._innovation(Y)
            stack._integrate(Y)
        if self.B > 1:
            clip_ufunc(stack._X12, stack._clip_lo, stack._clip_hi, out=stack._X12)
        self._fuse()
        if stack.residual_kind == "fault":
            np.abs(stack.fhat, out=stack.residuals)

    def _fuse(self) -> None:
        stack = self.stack
        if self.B == 1:
            np.copyto(stack.qhat, stack.x1[:, 0])
            np.copyto(stack.qdhat, stack.x2[:, 0])
            zf = stack.z[:, 0]
        else:
            np.copyto(stack.qhat, self._x1_own)
            np.multiply(stack._X23, self._w2, out=self._wtmp2)
            np.add.reduce(self._wtmp2, axis=2, out=stack._fused)
            zf = stack._fused[1]
        if not stack.reconstructs:
            return
        if self._mul_m is not None:
            self._mul_m()
            return
        for w, bank in enumerate(self.banks):
            if not self.active[w]:
                continue
            if bank._single:
                bank._eval.mul_m(zf[w], bank.fhat)
            else:
                np.dot(bank.nominal.mass_matrix(self.Y[w, 0]), zf[w], out=bank.fhat)
