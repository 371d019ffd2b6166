"""Extended Kalman filter on the nominal model, with an innovation test (``kalman``).

State x = (q, q̇) ∈ R²ⁿ per world, measurement y = q + v, v ~ N(0, R), R = diag(σ_y²)
(the encoders' datasheet noise). Over the control period ending at tick k the command τ
is held, and the nominal model's acceleration a(q, q̇, τ) = M(q)⁻¹(τ − C q̇ − G − D q̇)
(MuJoCo's ``mj_solveM`` on the observer's own MjData of each world's *nominal* model)
is held too:

    q⁻ = q + dt q̇ + dt²/2 a,    q̇⁻ = q̇ + dt a,
    P⁻ = F P Fᵀ + G Σ_w Gᵀ,     F = ∂(q⁻, q̇⁻)/∂(q, q̇),    G = (dt²/2, dt) ⊗ I,

where ∂a/∂q and ∂a/∂q̇ are forward differences (one evaluation of every perturbed state
of every world in one call) and Σ_w = diag(σ_w²) is an unknown acceleration, white over
the ticks, that stands for what the model does not know (mismatch, friction). It is
given in acceleration, the same on the rotary joints, so that the filter's gain is
alike on every joint and an unknown force on one joint, M⁻¹ f, is followed by the same
lag in every direction (in joint-force space: no cross-talk); σ_w in joint-force units
(M⁻¹ Σ M⁻¹), or a larger value on q5 alone, was measured to spread a fault's
transient onto the neighbours. Then
e = y − q⁻, S = P⁻_qq + R, K = P⁻Hᵀ S⁻¹, x ← x⁻ + K e, P ← (I − KH) P⁻ (I − KH)ᵀ + K R Kᵀ.

The innovation test is in joint-force coordinates: u = M K_q̇ e / dt [N or N·m] is the
force the filter injects at this tick to follow the encoders (an unknown constant force
f on joint j is followed, in steady state, by a mean u = f e_j: the signature is the
identity, and isolates actuators). Under the filter's own model u ~ N(0, Σ_u),
Σ_u = (M K_q̇) S (M K_q̇)ᵀ / dt², white over the ticks; each joint's normalised
z_j = u_j / √Σ_u,jj is averaged by an exponential window of time constant T_w
(α = 1 − e^(−dt/T_w)), s ← (1 − α) s + α z, and rescaled to unit variance:
r_j = |s_j| √((2 − α)/α). ``fhat`` is the same window on u itself. docs/observers.md.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from anat_mj.config.params import per_joint, positive
from anat_mj.errors import ScenarioError
from anat_mj.model.evaluate import WorldEvaluator
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.plant.encoders import EncoderConfig, encoder_arrays
from anat_mj.plant.layout import ModelLayout
from anat_mj.stages import Observer, ObserverOutput, OneWorld, ResidualSpec, world_axis

__all__ = ["DEFAULT_PROCESS_NOISE", "KalmanObserver", "datasheet_noise"]

#: σ_w [m/s² on the lift, rad/s² on the rotaries], per tick: one value on every rotary
#: joint (an anisotropic gain spreads a fault's transient onto the neighbours), the
#: smallest that keeps q5, the lightest link, near consistent (var of e_j/√S_jj near 1
#: on the fault-free ch3 runs, docs/observers.md).
DEFAULT_PROCESS_NOISE = (0.5, 2.0, 2.0, 2.0, 2.0)
#: Forward-difference step of the Jacobian [m or rad, m/s or rad/s].
JACOBIAN_STEP = 1e-6
#: Initial velocity standard deviation [m/s or rad/s] (the arm starts at rest).
INITIAL_VELOCITY_STD = 0.01


def datasheet_noise(model: mujoco.MjModel) -> np.ndarray:
    """The encoders' noise std [m or rad] that a controller knows from the datasheet:
    the model's sensor noise, with the quantisation's own std (resolution / √12) as a
    floor (as the supervisor's noise floor, anat_mj.loop.world)."""
    layout = ModelLayout.of(model)
    noise, resolution, _ = encoder_arrays(EncoderConfig(), model, layout)
    return np.maximum(noise, resolution / math.sqrt(12.0))


class KalmanObserver(Observer):
    """EKF on the nominal model; per-joint windowed normalised innovation, in joint-force
    coordinates; isolates actuator faults.

    ``qhat``, ``qdhat`` are the filter's a-posteriori estimates, ``fhat`` the windowed
    injected force [N or N·m], ``residuals`` the windowed |z| (unit variance under the
    filter's model). :attr:`nu` holds each tick's normalised position innovation
    e_j / √S_jj and :attr:`nis` eᵀS⁻¹e (for the consistency tests).

    Args:
        process_noise: σ_w [m/s² or rad/s²] per tick, scalar or per joint; the unknown
            acceleration the filter allows for. Default :data:`DEFAULT_PROCESS_NOISE`
            (5 joints).
        measurement_noise: σ_y [m or rad], scalar or per joint; None (default): the
            nominal model's encoder datasheet noise (:func:`datasheet_noise`). Set it
            where a scenario's ``sensors.noise_std`` differs from the model's.
        window: T_w [s], the innovation window's time constant. Default 0.02.
    """

    name = "kalman"
    isolates = "actuator"

    def __init__(
        self,
        *,
        process_noise: float | Sequence[float] | None = None,
        measurement_noise: float | Sequence[float] | None = None,
        window: float = 0.02,
    ) -> None:
        owner = self.name
        self._given = {"process_noise": process_noise, "measurement_noise": measurement_noise}
        for key, value in self._given.items():  # the shape against n waits for reset
            if value is not None:
                per_joint(owner, key, value, np.size(value) if np.ndim(value) == 1 else 1)
        self.window = positive(owner, "window", window)

    # ----------------------------------------------------------------- reset
    def reset(
        self, nominal: NominalStack | NominalModel, y0: np.ndarray, tau0: np.ndarray
    ) -> ResidualSpec:
        stack, one = world_axis(nominal)
        W, n, dt = stack.W, stack.n, stack.dt
        self.nominal, self.W, self.n, self.dt = stack, W, n, dt
        self.sigma_w, self.sigma_y = self._noises(stack)
        if self.window < dt:
            raise ScenarioError(
                f"{self.name}.window: expected >= the control period {dt:g} s, got {self.window!r}"
            )
        self.alpha = 1.0 - math.exp(-dt / self.window)
        self._scale = math.sqrt((2.0 - self.alpha) / self.alpha)
        self._eval = stack.evaluator()
        # every world's base state and its 2n perturbations, in one evaluator
        B = 2 * n + 1
        self._big_active = np.ones(W * B, bool)
        models = [m.model for m in stack.models for _ in range(B)]
        self._big = WorldEvaluator(models, self._big_active)
        self._dq = np.zeros((B, n))
        self._dv = np.zeros((B, n))
        self._dq[1 : n + 1] = JACOBIAN_STEP * np.eye(n)
        self._dv[n + 1 :] = JACOBIAN_STEP * np.eye(n)
        self._Qb, self._Vb, self._Tb, self._Ab = (np.zeros((W, B, n)) for _ in range(4))
        y0 = np.asarray(y0, dtype=float).reshape(W, n)
        self.qhat, self.qdhat = y0.copy(), np.zeros((W, n))
        self.P = np.zeros((W, 2 * n, 2 * n))
        self.P[:, :n, :n] = np.diag(self.sigma_y**2)
        self.P[:, n:, n:] = np.eye(n) * INITIAL_VELOCITY_STD**2
        self._R = np.diag(self.sigma_y**2)
        G = np.concatenate((0.5 * dt * dt * np.eye(n), dt * np.eye(n)))  # (2n, n)
        self._Qd = G @ np.diag(self.sigma_w**2) @ G.T
        self._M, self._h = np.zeros((W, n, n)), np.zeros((W, n))
        self._F = np.zeros((W, 2 * n, 2 * n))
        self._I2 = np.eye(2 * n)
        for key in ("fhat", "residuals", "nu", "_s", "_e"):
            setattr(self, key, np.zeros((W, n)))
        self.nis = np.zeros(W)
        self._started = False
        self._output = ObserverOutput(self.qhat, self.qdhat, self.fhat, self.residuals)
        self._one_world = OneWorld(self._output) if one else None
        names = tuple(
            f"{self.name}.tau{j[1:] if j.startswith('q') else j}" for j in stack.joint_names
        )
        return ResidualSpec(names, np.eye(n, dtype=bool), self.isolates)

    def _noises(self, stack: NominalStack) -> tuple[np.ndarray, np.ndarray]:
        """(σ_w, σ_y), each (n,), from the parameters or their defaults."""
        n = stack.n
        w = self._given["process_noise"]
        if w is None:
            if n != len(DEFAULT_PROCESS_NOISE):
                raise ScenarioError(
                    f"{self.name}.process_noise: the default is for "
                    f"{len(DEFAULT_PROCESS_NOISE)} joints; give {n} numbers [m/s² or rad/s²]"
                )
            w = DEFAULT_PROCESS_NOISE
        y = self._given["measurement_noise"]
        sigma_w = per_joint(self.name, "process_noise", w, n)
        if y is None:
            sigma_y = datasheet_noise(stack.model)
            if not np.all(sigma_y > 0):
                raise ScenarioError(
                    f"{self.name}.measurement_noise: the model's encoders have no noise "
                    f"({sigma_y.tolist()}); give {n} numbers > 0 [m or rad]"
                )
            return sigma_w, sigma_y
        return sigma_w, per_joint(self.name, "measurement_noise", y, n)

    # ---------------------------------------------------------------- update
    def update(self, t: float, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        if self._one_world is not None:
            self._update(*self._one_world.rows(y, tau))
            return self._one_world.output
        return self._update(y, tau)

    def _update(self, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        if self._started:  # the first tick ends no control period: nothing to predict
            self._predict(tau)
        self._correct(y)
        self._started = True
        return self._output

    def _predict(self, tau: np.ndarray) -> None:
        """x⁻ and P⁻ over the period, τ and a held (docs/observers.md)."""
        n, dt = self.n, self.dt
        self._big_active.reshape(self.W, -1)[...] = self.nominal.active[:, None]
        np.add(self.qhat[:, None, :], self._dq, out=self._Qb)
        np.add(self.qdhat[:, None, :], self._dv, out=self._Vb)
        self._Tb[...] = tau[:, None, :]
        flat = (a.reshape(-1, n) for a in (self._Qb, self._Vb, self._Tb, self._Ab))
        self._big.accelerations(*flat)
        a = self._Ab[:, 0]
        # J[w, i, o] = ∂a_o/∂x_i: rows 0..n−1 from q, n..2n−1 from q̇
        J = (self._Ab[:, 1:] - a[:, None, :]) / JACOBIAN_STEP
        F, Jt = self._F, np.swapaxes(J, 1, 2)  # Jt[w, o, i] = ∂a_o/∂x_i
        F[...] = self._I2
        F[:, :n, n:] += dt * np.eye(n)
        F[:, :n, :] += 0.5 * dt * dt * Jt
        F[:, n:, :] += dt * Jt
        self._eval.dynamics(self.qhat, self.qdhat, self._M, self._h)
        self.qhat += dt * self.qdhat + 0.5 * dt * dt * a
        self.qdhat += dt * a
        self.P = F @ self.P @ np.swapaxes(F, 1, 2) + self._Qd

    def _correct(self, y: np.ndarray) -> None:
        """Measurement update and the innovation test's statistics."""
        n, dt, P = self.n, self.dt, self.P
        e = np.subtract(y, self.qhat, out=self._e)
        S = P[:, :n, :n] + self._R
        Sinv = np.linalg.inv(S)
        K = P[:, :, :n] @ Sinv  # (W, 2n, n)
        Ke = (K @ e[:, :, None])[:, :, 0]
        self.qhat += Ke[:, :n]
        self.qdhat += Ke[:, n:]
        IKH = self._I2 - np.concatenate((K, np.zeros_like(K)), axis=2)
        self.P = IKH @ P @ np.swapaxes(IKH, 1, 2) + K @ self._R @ np.swapaxes(K, 1, 2)
        np.divide(e, np.sqrt(np.diagonal(S, axis1=1, axis2=2)), out=self.nu)
        self.nis[...] = (e * (Sinv @ e[:, :, None])[:, :, 0]).sum(axis=1)
        if not self._started:
            return  # the first tick: e = 0, nothing injected
        L = self._M @ K[:, n:, :] / dt  # u = L e [N or N·m]
        u = (L @ e[:, :, None])[:, :, 0]
        sd = np.sqrt(((L @ S) * L).sum(axis=2))  # √Σ_u,jj
        a = self.alpha
        self._s *= 1.0 - a
        self._s += a * (u / sd)
        self.fhat *= 1.0 - a
        self.fhat += a * u
        np.multiply(np.abs(self._s), self._scale, out=self.residuals)
