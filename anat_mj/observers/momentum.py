"""Generalized-momentum observer for actuator faults (``momentum``).

De Luca & Mattone (ICRA 2003); Haddadin, De Luca & Albu-Schäffer (IEEE T-RO 2017, §IV).
With p = M(q) q̇ and ṗ = τ + Cᵀ(q, q̇) q̇ − G(q) − D q̇ + τ_f, the residual

    r(t) = K (p(t) − p(0) − ∫₀ᵗ (τ + Cᵀ q̇ − G − D q̇ + r) ds)

obeys ṙ = K (τ_f − r): each r_j is a first-order low-pass of the unknown joint torque
τ_f,j with time constant 1/K_j, decoupled across joints (no M⁻¹ anywhere), so
``fhat = r`` and the signature is the identity.

Discrete form (every term from MuJoCo calls on the observer's own MjData of the
*nominal* model): Cᵀq̇ = Ṁq̇ − C q̇, and β = C q̇ + G + D q̇ is ``mj_rne`` minus
``qfrc_passive`` (as :meth:`anat_mj.model.nominal.NominalModel.bias_forces`), so the known
side of the balance over the control period ending at tick k is

    w_k = τ_k − β_k + (M_k − M_(k−1)) q̇_k / dt    [N·m]

(Ṁq̇ as the difference of M between ticks), u_k = (p_k − p_(k−1)) − dt w_k is dt τ_f
over the period, and the integral law is the recursion r_k = r_(k−1) + α (u_k / dt −
r_(k−1)), started at the first tick (p(0) = p at the first update: no control period
ends there). With α = K dt this *is* the formula above (differencing it between
ticks); the observer uses α = 1 − exp(−K dt), the exact zero-order-hold
discretisation of ṙ = K(τ_f − r), which keeps the time constant 1/K at any K dt and
needs no growing integral. q is the measurement y (clipped to the joint range); q̇ is
a filtered difference of y (``velocity``), H[q̇]. Since p = M H[q̇] ≈ H[p] lags the
momentum, w goes through the same stage(s) H (``matched``): u_k = Δp − dt H[w]_k, so
that r ≈ K/(s + K) H[τ_f] stays decoupled across joints while a fault accelerates one
of them (docs/observers.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from anat_mj.config.params import per_joint, positive, refuse_booleans
from anat_mj.errors import ScenarioError
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.observers.bank import clip_ufunc
from anat_mj.stages import Observer, ObserverOutput, OneWorld, ResidualSpec, world_axis

#: Velocity estimates from the encoder: one first-order low-pass of the difference
#: (y_k − y_(k−1))/dt, or two in cascade (critically damped, second order).
VELOCITY_SCHEMES = ("filtered_difference", "second_order")

__all__ = ["VELOCITY_SCHEMES", "MomentumObserver"]


class MomentumObserver(Observer):
    """Generalized-momentum residual, one per joint; isolates actuator faults.

    The observer has no position estimate of its own: ``qhat`` is the measurement y.
    ``qdhat`` is the first-order filtered difference of y (which a PD controller reads
    as its q̇), ``fhat = r`` [N or N·m] and ``residuals = |r|``.

    Args:
        gain: K [1/s], scalar or per joint; the residual's bandwidth. Default 10
            (measured trade-off of noise floor against delay, docs/observers.md).
        velocity_filter_hz: Cut-off of each low-pass stage of the velocity estimate
            [Hz], below the Nyquist frequency 1/(2 dt). Default 10.
        velocity: ``"second_order"`` (default) or ``"filtered_difference"``.
            The encoder difference's noise rises with frequency, so one first-order
            stage passes it flat up to Nyquist; a second stage (used in p and β only,
            not in ``qdhat``) cuts it as 1/ω.
        matched: Pass the known side of the balance, τ − β + Ṁq̇, through the same
            stage(s) H as q̇ (default True). p = M H[q̇] ≈ H[p] lags the true momentum;
            unmatched, the lag leaves K M_kj (H − 1) q̇_j in every r_k, a cross-talk
            transient when a fault accelerates joint j (measured: it isolates q2's
            fault as q3). Matched, ṙ ≈ K (H[τ_f] − r): decoupled, H's lag added.
        qdhat0: (n,) initial velocity [m/s or rad/s]; zeros when None (where
            the velocity stages start).
    """

    name = "momentum"
    isolates = "actuator"

    def __init__(
        self,
        *,
        gain: float | Sequence[float] = 10.0,
        velocity_filter_hz: float = 10.0,
        velocity: str = "second_order",
        matched: bool = True,
        qdhat0: Sequence[float] | None = None,
    ) -> None:
        owner = self.name
        # per joint needs n: check the shape against itself here, against n in reset
        refuse_booleans(f"{owner}.gain", gain)
        self._gain_given = gain
        per_joint(owner, "gain", gain, np.size(gain) if np.ndim(gain) == 1 else 1)
        self.velocity_filter_hz = positive(owner, "velocity_filter_hz", velocity_filter_hz)
        if velocity not in VELOCITY_SCHEMES:
            raise ScenarioError(
                f"{owner}.velocity: expected one of {list(VELOCITY_SCHEMES)}, got {velocity!r}"
            )
        self.velocity = str(velocity)
        if not isinstance(matched, bool):
            raise ScenarioError(f"{owner}.matched: expected true or false, got {matched!r}")
        self.matched = matched
        self._qdhat0 = None if qdhat0 is None else np.asarray(qdhat0, dtype=float)

    # ----------------------------------------------------------------- reset
    def reset(
        self, nominal: NominalStack | NominalModel, y0: np.ndarray, tau0: np.ndarray
    ) -> ResidualSpec:
        stack, one = world_axis(nominal)
        owner, W, n, dt = self.name, stack.W, stack.n, stack.dt
        self.nominal, self.W, self.n, self.dt = stack, W, n, dt
        self.gain = per_joint(owner, "gain", self._gain_given, n)
        if self.velocity_filter_hz >= 0.5 / dt:
            raise ScenarioError(
                f"{owner}.velocity_filter_hz: expected < the Nyquist frequency "
                f"{0.5 / dt:g} Hz of dt = {dt:g} s, got {self.velocity_filter_hz!r}"
            )
        qd0 = np.zeros(n) if self._qdhat0 is None else self._qdhat0
        if qd0.shape != (n,) or not np.all(np.isfinite(qd0)):
            raise ScenarioError(
                f"{owner}.qdhat0: expected {n} finite numbers, got {np.asarray(qd0).tolist()}"
            )
        self.alpha = 1.0 - np.exp(-self.gain * dt)  # (n,) per-tick residual update
        self._a = math.exp(-2.0 * math.pi * self.velocity_filter_hz * dt)
        self._1ma = 1.0 - self._a  # a stage's gain on its input
        self._b = self._1ma / dt  # the first stage's gain on the position step
        self._two_stage = self.velocity == "second_order"
        self._eval = stack.evaluator()
        self._lo = np.ascontiguousarray(stack.q_range[:, :, 0])
        self._hi = np.ascontiguousarray(stack.q_range[:, :, 1])
        y0 = np.asarray(y0, dtype=float).reshape(W, n)
        zeros = np.zeros((W, n))
        self._y_prev = y0.copy()
        self.qhat = y0.copy()
        # the controller reads qdhat, the first stage: the extra lag of a second stage
        # destabilises the thesis PD (kd/I ~ 80 /s; measured: τ saturates at ±20 N·m)
        self.qdhat = zeros + qd0
        self._v2 = zeros + qd0
        # M and p at this tick and the last one: two slots each, swapped every tick
        self._MM = np.zeros((2, W, n, n))
        self._PP = np.zeros((2, W, n))
        self._cur = 0
        for key in ("_q", "_beta", "_u", "_w", "_w1", "_w2", "_tmp", "r", "residuals"):
            setattr(self, key, zeros.copy())
        self._dM = np.zeros((W, n, n))
        self._k = 0  # ticks seen, up to 2
        self._qd = self._v2 if self._two_stage else self.qdhat  # the momentum's q̇
        self._wf = (self._w2 if self._two_stage else self._w1) if self.matched else self._w
        self.fhat = self.r  # r is the estimate of τ_f itself
        self._output = ObserverOutput(self.qhat, self.qdhat, self.fhat, self.residuals)
        self._one_world = OneWorld(self._output) if one else None
        M_prev, p_prev = self._MM[1], self._PP[1]
        self._evaluate(y0, self._qd, M_prev)
        _matvec(M_prev, self._qd, p_prev)  # p(0)
        names = tuple(f"{owner}.tau{j[1:] if j.startswith('q') else j}" for j in stack.joint_names)
        return ResidualSpec(names, np.eye(n, dtype=bool), self.isolates)

    def _evaluate(self, q: np.ndarray, qd: np.ndarray, M: np.ndarray) -> None:
        """M ← M(q) and self._beta ← C q̇ + G + D q̇ at (clip(q), q̇), every world."""
        clip_ufunc(q, self._lo, self._hi, out=self._q)
        self._eval.dynamics(self._q, qd, M, self._beta)

    def remap_sensor(
        self, world: int, joint: int, scale: float, shift: float, velocity: float | None = None
    ) -> bool:
        """Follow a corrected reading y' = scale·y + shift of ``joint`` in ``world``
        (:meth:`anat_mj.stages.Observer.remap_sensor`): the last reading and the
        velocity stages move into the new coordinates (or take ``velocity``), and
        M_(k−1), p_(k−1) are recomputed there, so the correction is no jump in q̇, M or
        Δp (a step of the reading would otherwise enter r as K M Δq̇, and ΔM q̇ / dt
        through the matched filter). What r integrated of the reading's jump before
        the correction decays with 1/K (it is not undone)."""
        w = world
        self._y_prev[w, joint] = scale * self._y_prev[w, joint] + shift
        for v in (self.qdhat, self._v2):
            v[w, joint] = scale * v[w, joint] if velocity is None else velocity
        q = clip_ufunc(self._y_prev[w], self._lo[w], self._hi[w])
        M, beta = self.nominal[w].dynamics(q, self._qd[w])  # the chain of _evaluate
        M_prev, p_prev = self._MM[1 - self._cur, w], self._PP[1 - self._cur, w]
        M_prev[...] = M
        self._beta[w] = beta  # β is redone by update
        np.dot(M_prev, self._qd[w], out=p_prev)
        return True

    # ---------------------------------------------------------------- update
    def _velocity(self, y: np.ndarray) -> None:
        """qdhat ← the first-order filtered difference of y; the momentum's q̇ is it, or
        (``second_order``) a second stage on it."""
        tmp, a = self._tmp, self._a
        np.subtract(y, self._y_prev, out=tmp)
        tmp *= self._b  # (1 − a) (y_k − y_(k−1)) / dt
        self._y_prev[...] = y
        self.qdhat *= a
        self.qdhat += tmp
        if self._two_stage:
            self._stage(self._v2, self.qdhat)

    def _stage(self, state: np.ndarray, x: np.ndarray) -> None:
        """One low-pass stage of the velocity's: state ← a·state + (1 − a)·x."""
        state *= self._a
        np.multiply(x, self._1ma, out=self._tmp)
        state += self._tmp

    def update(self, t: float, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        if self._one_world is not None:
            self._update(*self._one_world.rows(y, tau))
            return self._one_world.output
        return self._update(y, tau)

    def _update(self, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        self.qhat[...] = y
        self._velocity(y)
        cur = self._cur
        qd, u, w = self._qd, self._u, self._w
        M, M_prev, p, p_prev = self._MM[cur], self._MM[1 - cur], self._PP[cur], self._PP[1 - cur]
        self._evaluate(y, qd, M)
        _matvec(M, qd, p)
        # the momentum balance's known side over the period: w = τ − β + Ṁq̇ [N·m]
        np.subtract(tau, self._beta, out=w)
        np.subtract(M, M_prev, out=self._dM)
        _matvec(self._dM, qd, self._tmp)
        self._tmp /= self.dt
        w += self._tmp
        if self._k == 0:
            # no period ends at the first tick (its τ moved nothing): start here,
            # with the balance filter at rest on the first real w of the next tick
            self._k = 1
        else:
            if self.matched:
                if self._k == 1:
                    self._w1[:] = w
                    self._w2[:] = w
                    self._k = 2
                self._stage(self._w1, w)  # H[w] in self._wf: the velocity's stage(s)
                if self._two_stage:
                    self._stage(self._w2, self._w1)
            # r ← r + α ((Δp − dt w)/dt − r): the integral law, differenced between ticks
            np.subtract(p, p_prev, out=u)
            u /= self.dt
            u -= self._wf
            u -= self.r
            u *= self.alpha
            self.r += u
            np.abs(self.r, out=self.residuals)
        self._cur = 1 - cur
        return self._output


def _matvec(M: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out ← M x for every world: (W, n, n) by (W, n), numpy's stacked matmul (each
    world's dgemv, as np.dot; tests/test_evaluate.py)."""
    np.matmul(M, x[:, :, None], out=out[:, :, None])
