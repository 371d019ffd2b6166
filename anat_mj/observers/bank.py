"""The observer bank: schemes (DOS, GOS), model evaluation, residuals and fusion.

Every observer of anat-mj is a bank of ``B`` copies of one per-joint observer,
held as ``(W, B, n)`` state arrays (W worlds) and advanced in one vectorised update:

- ``dos`` (dedicated observer scheme, thesis tables 3.1, 3.2): ``B = 1``; joint i's
  output-injection channel is driven by sensor i only (the block-diagonal gain of
  eq. 3.27), so "observer i" is the i-th channel. Signature: the identity.
- ``gos`` (generalized observer scheme, table 4.1): ``B = n``; observer i is driven by
  every sensor but i: its joint i gets no output injection and is propagated by the
  nominal model alone. Signature: ``1 − I``.

The output-injection mask ``inj[b, j]`` (1 where observer b reads sensor j) is the
whole difference between the schemes. Subclasses implement the per-joint law in
:meth:`BankObserver._integrate`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import ClassVar

import numpy as np

from anat_mj.config.params import check_choice as _choice
from anat_mj.config.params import positive
from anat_mj.errors import ScenarioError
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.stages import Observer, ObserverOutput, OneWorld, ResidualSpec, world_axis

__all__ = ["BankObserver"]

try:  # the clip ufunc itself: one call, without np.clip's Python-level dispatch
    from numpy._core.umath import clip as clip_ufunc  # numpy >= 2
except ImportError:  # pragma: no cover - numpy 1.26
    from numpy.core.umath import clip as clip_ufunc

SCHEMES = ("dos", "gos")
#: Residual kinds: ``output`` = |y − q̂| (isolates sensors), ``fault`` = |Δτ̂| (actuators).
RESIDUAL_KINDS = ("output", "fault")
MODEL_EVALS = ("per_observer", "shared")


class BankObserver(Observer):
    """Base of the vectorised observer banks.

    Its arguments may be given by position (the observers take theirs by keyword only).

    Args:
        scheme: ``"dos"`` or ``"gos"``; the class default when None.
        residual: ``"output"`` or ``"fault"``; the class default when None.
        substeps: Euler sub-steps per control period (the model term is held).
        model_eval: ``"shared"`` (STW default) evaluates M, C q̇ + G + D q̇ once per tick,
            at y (STW) or the readers' mean of x̂1 (HGO), with the fused velocity: one model
            evaluation instead of B, a faulty position enters the coupling terms (the
            STW injection absorbs it; tables 3.1–4.1 hold, docs/results/fdi.md);
            ``"per_observer"`` (default of the HGOs) at every member's own configuration.
            Identical for DOS (B = 1).
        qhat0: (n,) initial position estimate [m or rad]; y0 when None.
        qdhat0: (n,) initial velocity estimate [m/s or rad/s]; zeros when None.
    """

    name: ClassVar[str] = "observer"
    default_scheme: ClassVar[str] = "dos"
    default_residual: ClassVar[str] = "output"
    #: Whether the model term uses the measured positions (STW, eq. 3.54) or x̂1 (HGO).
    model_at_measurement: ClassVar[bool] = False
    #: GOS velocity clamp [m/s or rad/s] of the open-loop (unread) joint.
    VMAX: ClassVar[float] = 20.0
    #: Whether the observer reconstructs an unknown input (fhat ≠ 0).
    reconstructs: ClassVar[bool] = False

    def __init__(
        self,
        scheme: str | None = None,
        residual: str | None = None,
        substeps: int = 1,
        model_eval: str = "shared",
        qhat0: Sequence[float] | None = None,
        qdhat0: Sequence[float] | None = None,
    ) -> None:
        owner = self.name
        self.scheme = _choice(owner, "scheme", scheme or self.default_scheme, SCHEMES)
        self.residual_kind = _choice(
            owner, "residual", residual or self.default_residual, RESIDUAL_KINDS
        )
        if self.residual_kind == "fault" and not self.reconstructs:
            raise ScenarioError(
                f"{owner}.residual: 'fault' needs an unknown-input observer "
                f"(stw_uio, stw_tosmo); expected 'output'"
            )
        self.substeps = int(positive(owner, "substeps", substeps, integer=True))
        self.model_eval = _choice(owner, "model_eval", model_eval, MODEL_EVALS)
        self._qhat0 = None if qhat0 is None else np.asarray(qhat0, dtype=float)
        self._qdhat0 = None if qdhat0 is None else np.asarray(qdhat0, dtype=float)
        self.isolates = "sensor" if self.residual_kind == "output" else "actuator"

    # ----------------------------------------------------------------- reset
    def _initial(self, key: str, value: np.ndarray | None, default: np.ndarray) -> np.ndarray:
        if value is None:
            return default
        if value.shape != default.shape[1:] or not np.all(np.isfinite(value)):
            raise ScenarioError(
                f"{self.name}.{key}: expected {default.shape[1]} finite numbers, "
                f"got {value.tolist()}"
            )
        return value

    def reset(
        self, nominal: NominalStack | NominalModel, y0: np.ndarray, tau0: np.ndarray
    ) -> ResidualSpec:
        stack, one = world_axis(nominal)
        W, n = stack.W, stack.n
        self.nominal, self.W, self.n, self.dt = stack, W, n, stack.dt
        self.h = stack.dt / self.substeps
        self.B = B = 1 if self.scheme == "dos" else n
        self.inj = np.ones((1, n)) if B == 1 else 1.0 - np.eye(n)
        y0 = np.asarray(y0, dtype=float).reshape(W, n)
        q0 = self._initial("qhat0", self._qhat0, y0.copy())
        qd0 = self._initial("qdhat0", self._qdhat0, np.zeros((W, n)))
        # one model evaluation per tick and world (DOS, or GOS "shared"): MuJoCo's own
        # factorised solve, acc (W, 1, n) broadcast over the bank; else one per member
        self._single = B == 1 or self.model_eval == "shared"
        self._eval = stack.evaluator() if self._single else None
        self._cfg = np.zeros((W, n) if self._single else (W, B, n))
        self._M = np.zeros((W, B, n, n))
        self._rhs = np.zeros((W, B, n))
        self._allocate(W, B, n)
        self._one_world = OneWorld(self._output) if one else None
        self.x1[:] = self._members(np.broadcast_to(q0, (W, n)))
        self.x2[:] = self._members(np.broadcast_to(qd0, (W, n)))
        self.qhat[:] = q0
        self.qdhat[:] = qd0
        self._lo = np.ascontiguousarray(stack.q_range[:, :, 0])  # (W, n)
        self._hi = np.ascontiguousarray(stack.q_range[:, :, 1])
        self._w = self.inj / self.inj.sum(axis=0)  # fusion weights: mean over readers of j
        self._wtmp = np.zeros((W, B, n))
        self._wtmp2 = np.zeros((2, W, B, n))
        vmax = np.full((W, n), self.VMAX)
        # the GOS clamps of x̂1 (joint range) and x̂2 (±VMAX) as one stacked pair, at
        # full shape: a broadcast operand costs about as much as a second call
        if B > 1:
            full = (2, W, B, n)
            self._clip_lo, self._clip_hi = (
                np.ascontiguousarray(np.broadcast_to(np.stack(pair)[:, :, None, :], full))
                for pair in ((self._lo, -vmax), (self._hi, vmax))
            )
            self._w2 = self.full(self._w, 2)  # the fusion weights for (x̂2, z) at once
        self._reset_law(n)
        return self._residual_spec(stack)

    def _members(self, rows: np.ndarray) -> np.ndarray:
        """(W, n) rows as the members' (W, B, n) operand: a DOS bank has no member
        axis (B = 1: its state is (W, n), one fewer dimension for every call)."""
        return rows if self.B == 1 else rows[:, None, :]

    def _allocate(self, W: int, B: int, n: int) -> None:
        """The per-tick state of W worlds' banks and its views: ``X``, ``D`` (3, W, B, n)
        (x̂1, x̂2, z and their increments), ``e``, ``abs_e`` (W, B, n), ``acc`` (W, 1 or
        B, n), ``fused`` (2, W, n) (q̂̇, ẑ), ``qhat``, ``fhat``, ``residuals`` (W, n); a
        DOS bank (B = 1) drops the member axis: (3, W, n), (W, n)."""
        members = (W, n) if B == 1 else (W, B, n)
        X = self._X = np.zeros((3, *members))
        self.x1, self.x2, self.z = X[0], X[1], X[2]
        self._X12, self._X23 = X[:2], X[1:]
        self._D = np.zeros((3, *members))
        self.e, self._abs_e = np.zeros(members), np.zeros(members)
        self.acc = np.zeros((W, n) if B == 1 else (W, 1 if self._single else B, n))
        self._acc2 = self.acc.reshape(W, -1)  # (W, n) when single: the evaluator's rows
        self._fused = np.zeros((2, W, n))  # fused (q̂̇, ẑ): one weighted sum for both
        self.qdhat = self._fused[0]
        self.qhat, self.fhat, self.residuals = np.zeros((W, n)), np.zeros((W, n)), np.zeros((W, n))
        # GOS: x̂1_j^(j), the diagonal of each world's x̂1, as a strided view
        self._x1_own = self.x1.reshape(W, -1)[:, :: n + 1] if B > 1 else None
        # the fused unknown input (z of the one member, or the readers' mean): one view
        self._zf = self.z if B == 1 else self._fused[1]
        # one output object for the run: its arrays are updated in place every tick
        self._output = ObserverOutput(self.qhat, self.qdhat, self.fhat, self.residuals)
        self._law_views()

    def _law_views(self) -> None:
        """Build the law's views of the state and increments (subclasses)."""

    def full(self, a: np.ndarray, lead: int | None = None) -> np.ndarray:
        """``a`` broadcast to a contiguous (B, n), or (lead, 1, B, n) array (a gain of
        every world: the world axis broadcasts; (lead, 1, n) for a DOS bank)."""
        if lead is None:
            return np.ascontiguousarray(np.broadcast_to(a, (self.B, self.n)))
        stacked = np.broadcast_to(a, (lead, self.B, self.n))
        return np.ascontiguousarray(stacked if self.B == 1 else stacked[:, None])

    def _residual_spec(self, nominal: NominalStack) -> ResidualSpec:
        tag = "q" if self.residual_kind == "output" else "tau"
        joints = nominal.joint_names
        # DOS names the joint its channel reads; GOS names the sensor observer i omits.
        names = tuple(
            f"{self.name}.{self.scheme}.{tag}{j[1:] if j.startswith('q') else j}" for j in joints
        )
        gos_output = self.scheme == "gos" and self.residual_kind == "output"
        signature = ~np.eye(self.n, dtype=bool) if gos_output else np.eye(self.n, dtype=bool)
        return ResidualSpec(names, signature, self.isolates)

    def _reset_law(self, n: int) -> None:
        """Per-law preallocation and gains (subclasses)."""

    def remap_sensor(
        self, world: int, joint: int, scale: float, shift: float, velocity: float | None = None
    ) -> bool:
        """Move the members that read sensor ``joint`` of ``world`` into the new reading
        coordinates (:meth:`anat_mj.stages.Observer.remap_sensor`); a GOS member that
        does not read it keeps its own open-loop estimate. Given a ``velocity``, the
        readers' x̂2 takes it and their unknown input of that joint restarts from 0:
        both still carry the transient of the reading's jump, which is not motion."""
        readers = self.inj[:, joint] > 0
        x1, x2, z = (a[world].reshape(self.B, -1) for a in (self.x1, self.x2, self.z))
        x1[readers, joint] *= scale
        x1[readers, joint] += shift
        if velocity is None:
            x2[readers, joint] *= scale
            z[readers, joint] *= scale
        else:
            x2[readers, joint] = velocity
            z[readers, joint] = 0.0
        return True  # the fused outputs follow at the next update

    # ---------------------------------------------------------------- update
    def _model(self, y: np.ndarray, tau: np.ndarray) -> None:
        """acc = M(q_b)⁻¹ (τ − C q̇ − G − D q̇): once per world (DOS, shared) or per
        member. STW: at the measurement y; HGO: at the (fused) estimate."""
        cfg = self._cfg
        if self._single:
            if self.model_at_measurement:
                clip_ufunc(y, self._lo, self._hi, out=cfg)
            else:  # HGO: the mean over the readers of each joint (the fused qhat of a
                np.multiply(self._w, self.x1, out=self._wtmp)  # GOS is open loop)
                self._wtmp.sum(axis=1, out=cfg)
                clip_ufunc(cfg, self._lo, self._hi, out=cfg)
            self._eval.accelerations(cfg, self.qdhat, tau, self._acc2)
            return
        if self.model_at_measurement:
            cfg[:] = y[:, None, :]
            own = np.arange(self.B)  # the unread joint: the member's own estimate
            cfg[:, own, own] = self.x1[:, own, own]
        else:
            cfg[:] = self.x1
        clip_ufunc(cfg, self._lo[:, None, :], self._hi[:, None, :], out=cfg)
        for w in np.flatnonzero(self.nominal.active):
            nominal = self.nominal[w]
            for b in range(self.B):
                M, hb = nominal.dynamics(cfg[w, b], self.x2[w, b])
                self._M[w, b] = M
                np.subtract(tau[w], hb, out=self._rhs[w, b])
        self.acc[:] = np.linalg.solve(self._M, self._rhs[..., None])[..., 0]

    def _innovation(self, Y: np.ndarray) -> None:
        """e = inj ⊙ (y − x̂1) and |e|, which the laws' sub-steps read; Y is y as the
        members' operand (:meth:`_members`)."""
        np.subtract(Y, self.x1, out=self.e)
        self.e *= self.inj
        np.abs(self.e, out=self._abs_e)

    def update(self, t: float, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        if self._one_world is not None:
            self._update(*self._one_world.rows(y, tau))
            return self._one_world.output
        return self._update(y, tau)

    def _update(self, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        Y = self._members(y)
        self._innovation(Y)
        # the a-priori innovation y(t) − x̂1(t⁻): DOS channel j, or GOS member i's worst
        if self.B == 1:
            self.residuals[...] = self._abs_e
        else:
            np.maximum.reduce(self._abs_e, axis=2, out=self.residuals)  # over joints
        self._model(y, tau)
        for i in range(self.substeps):
            if i:  # the first sub-step uses the innovation of the residuals
                self._innovation(Y)
            self._integrate(Y)
        if self.B > 1:
            # the unread joint runs open loop: keep it in the joint range and at a
            # physical speed so an unmatched fault cannot drive the model to overflow
            clip_ufunc(self._X12, self._clip_lo, self._clip_hi, out=self._X12)
        self._fuse(y)
        if self.residual_kind == "fault":
            np.abs(self.fhat, out=self.residuals)
        return self._output

    def _integrate(self, Y: np.ndarray) -> None:
        """One explicit-Euler sub-step of length ``self.h`` (subclasses), from the
        innovation ``self.e`` and ``self._abs_e`` of :meth:`_innovation`."""
        raise NotImplementedError

    def _fuse(self, y: np.ndarray) -> None:
        """Bank → one estimate per world (see docs/observers.md, "Fusion")."""
        if self.B == 1:
            self.qhat[...] = self.x1
            self.qdhat[...] = self.x2
        else:
            # position: the member that does not read sensor j (what replaces it when
            # sensor j is isolated); velocity and unknown input: mean of the readers of j
            # (both in one weighted sum over the bank; z stays 0 without an input)
            self.qhat[...] = self._x1_own
            np.multiply(self._X23, self._w2, out=self._wtmp2)
            np.add.reduce(self._wtmp2, axis=2, out=self._fused)
        zf = self._zf
        if not self.reconstructs:
            return
        if self._single:  # M at this tick's configuration (y for the STW observers)
            self._eval.mul_m(zf, self.fhat)
            return
        for w in np.flatnonzero(self.nominal.active):
            np.dot(self.nominal[w].mass_matrix(y[w]), zf[w], out=self.fhat[w])
