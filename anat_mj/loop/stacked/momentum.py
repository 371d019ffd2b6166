"""The momentum observers of a batch's worlds as one stack (anat_mj.loop.stacked)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from anat_mj.loop.stacked.copies import BoundRows
from anat_mj.loop.stacked.dynamics import WorldCalls, native_dynamics
from anat_mj.observers.bank import clip_ufunc
from anat_mj.observers.momentum import MomentumObserver

__all__ = ["StackedMomentum", "stackable_momentum"]

#: MomentumObserver.STATE fields that swap between this tick and the last one.
_SWAPPED = ("_M", "_M_prev", "_p", "_p_prev")


def stackable_momentum(observers: Sequence[object]) -> bool:
    """Whether one momentum observer per world can run as :class:`StackedMomentum`."""
    if len(observers) < 2 or not all(type(o) is MomentumObserver for o in observers):
        return False
    key = observers[0].stack_key()  # type: ignore[attr-defined]
    return all(o.stack_key() == key for o in observers[1:])  # type: ignore[attr-defined]


class StackedMomentum:
    """W worlds' generalized-momentum observers in one update.

    The velocity filter, the momentum balance and the residual law run on (W, n)
    arrays; M(q), C q̇ + G + D q̇ (each world's own nominal model), p = M q̇ and Ṁ q̇
    stay per world. M and p of this tick and the last live in two slots each, swapped
    every tick as the observer swaps its own buffers.

    Args:
        banks: One reset :class:`MomentumObserver` per world
            (:func:`stackable_momentum`). Their state moves into the stack.
    """

    def __init__(self, banks: Sequence[MomentumObserver]) -> None:
        self.banks = list(banks)
        first = self.banks[0]
        W, n = len(self.banks), first.n
        self.W, self.n = W, n
        self.MM = np.zeros((2, W, n, n))  # slots of M: this tick's is self.MM[self.cur]
        self.PP = np.zeros((2, W, n))
        self.cur = 0
        self.arrays = {
            key: np.zeros((W, n, n) if key == "_dM" else (W, n))
            for key in MomentumObserver.STATE
            if key not in _SWAPPED
        }
        for w, bank in enumerate(self.banks):
            views = {key: arr[w] for key, arr in self.arrays.items()}
            views |= {"_M": self.MM[0, w], "_M_prev": self.MM[1, w]}
            views |= {"_p": self.PP[0, w], "_p_prev": self.PP[1, w]}
            bank._bind(views)
        self.alpha = np.stack([b.alpha for b in self.banks])
        self.a, self.b, self.one_minus_a = first._a, first._b, first._1ma
        self.dt, self.two_stage, self.matched = first.dt, first._two_stage, first.matched
        self.k = first._k
        self.Y = np.zeros((W, n))
        self.tau = np.zeros((W, n))
        self.active = np.ones(W, bool)  # also read by the C evaluations
        self._evaluations = self._native_evaluations()
        self._inputs = BoundRows([self.Y, self.tau], self.active)

    def bind(self, readings: Sequence[np.ndarray], torques: Sequence[np.ndarray]) -> None:
        """The per-world reading and torque lists every :meth:`update` receives (these
        list objects, holding the same arrays every tick): they are then gathered into
        the stack in one C call."""
        self._inputs.bind(readings, torques)

    def _native_evaluations(self) -> tuple[WorldCalls, WorldCalls] | None:
        """Every world's M(q) and C q̇ + G + D q̇ in one C call, one call object per slot
        of M; the configurations are clipped for all worlds at once first."""
        if native_dynamics() is None:
            return None
        self._lo = np.stack([b._lo for b in self.banks])
        self._hi = np.stack([b._hi for b in self.banks])
        self._q = np.zeros((self.W, self.n))
        x = self.arrays
        qd = x["_v2"] if self.two_stage else x["qdhat"]
        calls = []
        for slot in (0, 1):
            rows = [
                (b.m, b.d, self._q[w], qd[w], self.MM[slot, w].reshape(-1), x["_beta"][w], None)
                for w, b in enumerate(self.banks)
            ]
            calls.append(WorldCalls("dynamics", rows, self.active))
        return calls[0], calls[1]

    def freeze(self, w: int) -> None:
        """World w has ended: it is no longer evaluated (its rows stay finite)."""
        self.active[w] = False

    def update(self, readings: Sequence[np.ndarray], torques: Sequence[np.ndarray]) -> None:
        """Advance every world by one control period, as MomentumObserver.update."""
        x, Y, active = self.arrays, self.Y, self.active
        self._inputs(readings, torques)
        np.copyto(x["qhat"], Y)
        tmp, qdhat, v2 = x["_tmp"], x["qdhat"], x["_v2"]
        np.subtract(Y, x["_y_prev"], out=tmp)
        tmp *= self.b
        np.copyto(x["_y_prev"], Y)
        qdhat *= self.a
        qdhat += tmp
        if self.two_stage:
            v2 *= self.a
            np.multiply(qdhat, self.one_minus_a, out=tmp)
            v2 += tmp
        qd = v2 if self.two_stage else qdhat
        M, M_prev = self.MM[self.cur], self.MM[1 - self.cur]
        p, p_prev = self.PP[self.cur], self.PP[1 - self.cur]
        if self._evaluations is not None:
            clip_ufunc(Y, self._lo, self._hi, out=self._q)
            self._evaluations[self.cur]()
            for w in range(self.W):
                if active[w]:
                    np.dot(M[w], qd[w], out=p[w])
        else:
            for w, bank in enumerate(self.banks):
                if active[w]:
                    bank._evaluate(Y[w], qd[w], M[w])
                    np.dot(M[w], qd[w], out=p[w])
        wv, dM = x["_w"], x["_dM"]
        np.subtract(self.tau, x["_beta"], out=wv)
        np.subtract(M, M_prev, out=dM)
        for w in range(self.W):
            if active[w]:
                np.dot(dM[w], qd[w], out=tmp[w])
        tmp /= self.dt
        wv += tmp
        if self.k == 0:
            self._advance_k(1)
        else:
            if self.matched:
                if self.k == 1:
                    x["_w1"][:] = wv
                    x["_w2"][:] = wv
                    self._advance_k(2)
                self._lowpass(wv)
            u, r = x["_u"], x["r"]
            np.subtract(p, p_prev, out=u)
            u /= self.dt
            u -= (x["_w2"] if self.two_stage else x["_w1"]) if self.matched else wv
            u -= r
            u *= self.alpha
            r += u
            np.abs(r, out=x["residuals"])
        self.cur = 1 - self.cur
        for bank in self.banks:
            bank._M, bank._M_prev = bank._M_prev, bank._M
            bank._p, bank._p_prev = bank._p_prev, bank._p

    def _advance_k(self, k: int) -> None:
        self.k = k
        for bank in self.banks:
            bank._k = k

    def _lowpass(self, wv: np.ndarray) -> None:
        x, tmp = self.arrays, self.arrays["_tmp"]
        w1, w2 = x["_w1"], x["_w2"]
        w1 *= self.a
        np.multiply(wv, self.one_minus_a, out=tmp)
        w1 += tmp
        if self.two_stage:
            w2 *= self.a
            np.multiply(w1, self.one_minus_a, out=tmp)
            w2 += tmp
