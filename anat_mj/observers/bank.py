"""The observer bank: schemes (DOS, GOS), model evaluation, residuals and fusion.

Every observer of anat-mj is a bank of ``B`` copies of one per-joint observer,
held as ``(B, n)`` state arrays and advanced in one vectorised update:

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
from anat_mj.stages import Observer, ObserverOutput, ResidualSpec
from anat_mj.model.nominal import NominalModel
from anat_mj.observers.dynamics import ModelEvaluator

__all__ = ["BankObserver", "world_state"]

try:  # the clip ufunc itself: one call, without np.clip's Python-level dispatch
    from numpy._core.umath import clip as clip_ufunc  # numpy >= 2
except ImportError:  # pragma: no cover - numpy 1.26
    from numpy.core.umath import clip as clip_ufunc

SCHEMES = ("dos", "gos")
#: Residual kinds: ``output`` = |y − q̂| (isolates sensors), ``fault`` = |Δτ̂| (actuators).
RESIDUAL_KINDS = ("output", "fault")
MODEL_EVALS = ("per_observer", "shared")


def world_state(state: dict[str, np.ndarray], w: int) -> dict[str, np.ndarray]:
    """World ``w``'s views of :meth:`BankObserver.state_arrays`."""
    lead = ("X", "D", "fused")
    return {key: arr[:, w] if key in lead else arr[w] for key, arr in state.items()}


class BankObserver(Observer):
    """Base of the vectorised observer banks.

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
        *,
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
        if value.shape != default.shape or not np.all(np.isfinite(value)):
            raise ScenarioError(
                f"{self.name}.{key}: expected {default.size} finite numbers, got {value.tolist()}"
            )
        return value

    def reset(self, nominal: NominalModel, y0: np.ndarray, tau0: np.ndarray) -> ResidualSpec:
        n = nominal.n
        self.nominal = nominal
        self.n = n
        self.dt = nominal.dt
        self.h = nominal.dt / self.substeps
        B = 1 if self.scheme == "dos" else n
        self.B = B
        self.inj = np.ones((1, n)) if B == 1 else 1.0 - np.eye(n)
        self._n_readers = self.inj.sum(axis=0)  # how many bank members read sensor j
        y0 = np.asarray(y0, dtype=float)
        q0 = self._initial("qhat0", self._qhat0, y0.copy())
        qd0 = self._initial("qdhat0", self._qdhat0, np.zeros(n))
        # one model evaluation per tick (DOS, or GOS "shared"): MuJoCo's own factorised
        # solve, acc (1, n) broadcast over the bank; else one per member, numpy-batched
        self._single = B == 1 or self.model_eval == "shared"
        self._eval = ModelEvaluator(nominal) if self._single else None
        self._cfg = np.zeros((1 if self._single else B, n))
        self._M = np.zeros((B, n, n))
        self._rhs = np.zeros((B, n))
        self._state: dict[str, np.ndarray] | None = None
        self._bind(world_state(self.state_arrays(1), 0))
        self.x1[:] = q0
        self.x2[:] = qd0
        self.qhat[:] = q0
        self.qdhat[:] = qd0
        self._lo = nominal.q_range[:, 0].copy()
        self._hi = nominal.q_range[:, 1].copy()
        self._own = (np.arange(B), np.arange(B))  # GOS: member i's own (unread) joint i
        self._w = self.inj / self.inj.sum(axis=0)  # fusion weights: mean over readers of j
        self._wtmp = np.zeros((B, n))
        self._wtmp2 = np.zeros((2, B, n))
        self._vmin = np.full(n, -self.VMAX)
        self._vmax = np.full(n, self.VMAX)
        # the GOS clamps of x̂1 (joint range) and x̂2 (±VMAX) as one stacked pair, at
        # full shape: a broadcast operand costs about as much as a second call
        self._clip_lo = self.full(np.stack([self._lo, self._vmin])[:, None, :], 2)
        self._clip_hi = self.full(np.stack([self._hi, self._vmax])[:, None, :], 2)
        self._w2 = self.full(self._w, 2)  # the fusion weights for (x̂2, z) at once
        self._reset_law(n)
        return self._residual_spec(nominal)

    def state_arrays(self, worlds: int) -> dict[str, np.ndarray]:
        """Zeroed per-tick state of ``worlds`` copies of this bank, the world axis after
        the stacking axis of ``X``, ``D`` (3, W, B, n) and ``fused`` (2, W, n), first in
        the others: ``e``, ``abs_e`` (W, B, n), ``acc`` (W, 1 or B, n), ``qhat``,
        ``fhat``, ``residuals`` (W, n). One world is :func:`world_state`'s views."""
        B, n = self.B, self.n
        return {
            "X": np.zeros((3, worlds, B, n)),
            "D": np.zeros((3, worlds, B, n)),
            "e": np.zeros((worlds, B, n)),
            "abs_e": np.zeros((worlds, B, n)),
            "acc": np.zeros((worlds, 1 if self._single else B, n)),
            "fused": np.zeros((2, worlds, n)),
            "qhat": np.zeros((worlds, n)),
            "fhat": np.zeros((worlds, n)),
            "residuals": np.zeros((worlds, n)),
        }

    def _bind(self, state: dict[str, np.ndarray]) -> None:
        """Hold the per-tick state in ``state``'s arrays (the current values are copied
        in) and rebuild every view of it: the batch (anat_mj.loop.stacked) binds each
        world's bank to its slice of one stacked state and advances all at once."""
        if self._state is not None:
            for key, arr in state.items():
                np.copyto(arr, self._state[key])
        self._state = state
        X = self._X = state["X"]
        self.x1, self.x2, self.z = X[0], X[1], X[2]
        self._X12, self._X23 = X[:2], X[1:]
        self._D = state["D"]
        self.e, self._abs_e, self.acc = state["e"], state["abs_e"], state["acc"]
        self._fused = state["fused"]  # fused (q̂̇, ẑ): one weighted sum per tick for both
        self.qdhat = self._fused[0]
        self.qhat, self.fhat, self.residuals = state["qhat"], state["fhat"], state["residuals"]
        # GOS: x̂1_j^(j), the diagonal of x̂1, as a strided view (no fancy indexing)
        n = self.x1.shape[-1]
        self._x1_own = self.x1.reshape(-1)[:: n + 1] if self.x1.ndim == 2 and self.B > 1 else None
        # one output object for the run: its arrays are updated in place every tick
        self._output = ObserverOutput(self.qhat, self.qdhat, self.fhat, self.residuals)
        self._law_views()

    def _law_views(self) -> None:
        """Rebuild the law's views of the state and increments (subclasses)."""

    def stack_key(self) -> tuple:
        """What banks must share to be advanced as one stack (anat_mj.loop.stacked)."""
        return (
            type(self),
            self.scheme,
            self.residual_kind,
            self.substeps,
            self.model_eval,
            self.B,
            self.n,
            self.h,
        )

    #: Per-joint gain arrays of the law and their member axis, stacked over worlds.
    stacked_gains: ClassVar[dict[str, int]] = {"_clip_lo": 1, "_clip_hi": 1}

    def full(self, a: np.ndarray, lead: int | None = None) -> np.ndarray:
        """``a`` broadcast to a contiguous (B, n) or (lead, B, n) array."""
        shape = (self.B, self.n) if lead is None else (lead, self.B, self.n)
        return np.ascontiguousarray(np.broadcast_to(a, shape))

    def _residual_spec(self, nominal: NominalModel) -> ResidualSpec:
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
        self, joint: int, scale: float, shift: float, velocity: float | None = None
    ) -> bool:
        """Move the members that read sensor ``joint`` into the new reading
        coordinates (:meth:`anat_mj.stages.Observer.remap_sensor`); a GOS member that
        does not read it keeps its own open-loop estimate. Given a ``velocity``, the
        readers' x̂2 takes it and their unknown input of that joint restarts from 0:
        both still carry the transient of the reading's jump, which is not motion."""
        readers = self.inj[:, joint] > 0
        self.x1[readers, joint] *= scale
        self.x1[readers, joint] += shift
        if velocity is None:
            self.x2[readers, joint] *= scale
            self.z[readers, joint] *= scale
        else:
            self.x2[readers, joint] = velocity
            self.z[readers, joint] = 0.0
        return True  # the fused outputs follow at the next update

    # ---------------------------------------------------------------- update
    def _clip_into(self, out: np.ndarray, x: np.ndarray) -> None:
        clip_ufunc(x, self._lo, self._hi, out=out)

    def _model(self, y: np.ndarray, tau: np.ndarray) -> None:
        """acc = M(q_b)⁻¹ (τ − C q̇ − G − D q̇): once (DOS, shared) or per member."""
        cfg = self._cfg
        if self._single:
            self._single_configuration(y)
            self._eval.acceleration_at_qpos(self.qdhat, tau, self.acc)
            return
        if self.model_at_measurement:
            cfg[:] = y
            cfg[self._own] = self.x1[self._own]  # the unread joint: the member's own estimate
        else:
            cfg[:] = self.x1
        self._clip_into(cfg, cfg)
        for b in range(self.B):
            M, hb = self.nominal.dynamics(cfg[b], self.x2[b])
            self._M[b] = M
            np.subtract(tau, hb, out=self._rhs[b])
        self.acc[:] = np.linalg.solve(self._M, self._rhs[..., None])[..., 0]

    def _single_configuration(self, y: np.ndarray) -> None:
        """The configuration of the one shared evaluation, clipped, into the evaluator's
        qpos. STW: at the measurement y; HGO: at the (fused) estimate."""
        q = self._eval.qpos
        if self.model_at_measurement:
            self._clip_into(q, y)
        else:  # HGO: the mean over the readers of each joint (the fused qhat of a
            np.multiply(self._w, self.x1, out=self._wtmp)  # GOS is open loop)
            self._wtmp.sum(axis=0, out=q)
            self._clip_into(q, q)

    def qhat_cfg(self, y: np.ndarray) -> np.ndarray:
        """The configuration of a shared model evaluation."""
        return y if self.model_at_measurement else self.qhat

    def _innovation(self, y: np.ndarray) -> None:
        """e = inj ⊙ (y − x̂1) and |e|, which the laws' sub-steps read."""
        np.subtract(y, self.x1, out=self.e)
        self.e *= self.inj
        np.abs(self.e, out=self._abs_e)

    def update(self, t: float, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        self._innovation(y)
        self._output_residuals()
        self._model(y, tau)
        for i in range(self.substeps):
            if i:  # the first sub-step uses the innovation of the residuals
                self._innovation(y)
            self._integrate(y)
        if self.B > 1:
            # the unread joint runs open loop: keep it in the joint range and at a
            # physical speed so an unmatched fault cannot drive the model to overflow
            clip_ufunc(self._X12, self._clip_lo, self._clip_hi, out=self._X12)
        self._fuse(y)
        if self.residual_kind == "fault":
            np.abs(self.fhat, out=self.residuals)
        return self._output

    def _output_residuals(self) -> None:
        # the a-priori innovation y(t) − x̂1(t⁻): DOS channel j, or GOS member i's worst
        if self.B == 1:
            np.copyto(self.residuals, self._abs_e[0])
        else:
            np.maximum.reduce(self._abs_e, axis=1, out=self.residuals)

    def _integrate(self, y: np.ndarray) -> None:
        """One explicit-Euler sub-step of length ``self.h`` (subclasses), from the
        innovation ``self.e`` and ``self._abs_e`` of :meth:`_innovation`."""
        raise NotImplementedError

    def _fuse(self, y: np.ndarray) -> None:
        """Bank → one estimate (see docs/observers.md, "Fusion")."""
        if self.B == 1:
            np.copyto(self.qhat, self.x1[0])
            np.copyto(self.qdhat, self.x2[0])
            zf = self.z[0]
        else:
            # position: the member that does not read sensor j (what replaces it when
            # sensor j is isolated); velocity and unknown input: mean of the readers of j
            # (both in one weighted sum over the bank; z stays 0 without an input)
            np.copyto(self.qhat, self._x1_own)
            np.multiply(self._X23, self._w2, out=self._wtmp2)
            np.add.reduce(self._wtmp2, axis=1, out=self._fused)
            zf = self._fused[1]
        if not self.reconstructs:
            return
        if self._single:  # M at this tick's configuration (y for the STW observers)
            self._eval.mul_m(zf, self.fhat)
        else:
            np.dot(self.nominal.mass_matrix(y), zf, out=self.fhat)
