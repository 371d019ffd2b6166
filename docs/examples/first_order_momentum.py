"""A plug-in observer: the generalized-momentum residual with a first-order velocity.

r_k = r_(k-1) + α ((p_k − p_(k-1)) / dt − (τ − β + Ṁ q̇) − r_(k-1)), with p = M(y) q̇,
β = C q̇ + G + D q̇, q̇ a filtered difference of y and α = 1 − exp(−K dt): each r_j is
a first-order low-pass of joint j's unknown torque (De Luca and Mattone, ICRA 2003).
Every array has the world axis first, so one instance steps every world of a batch.
"""

import numpy as np

from anat_mj.errors import ScenarioError
from anat_mj.model.nominal import NominalStack
from anat_mj.stages import Observer, ObserverOutput, ResidualSpec


class FirstOrderMomentum(Observer):
    """Args: gain K [1/s]; velocity_filter_hz, the velocity's cut-off [Hz]."""

    name = "fo_momentum"

    def __init__(self, gain: float = 10.0, velocity_filter_hz: float = 10.0) -> None:
        if not (gain > 0 and velocity_filter_hz > 0):
            raise ScenarioError(f"gain, velocity_filter_hz: expected > 0, got {gain}, "
                                f"{velocity_filter_hz}")  # fmt: skip
        self.gain, self.cutoff = float(gain), float(velocity_filter_hz)

    def reset(self, nominal: NominalStack, y0: np.ndarray, tau0: np.ndarray) -> ResidualSpec:
        W, n, self.dt = nominal.W, nominal.n, nominal.dt
        self.alpha = 1.0 - np.exp(-self.gain * self.dt)
        self.a = np.exp(-2.0 * np.pi * self.cutoff * self.dt)
        self.model = nominal.evaluator()  # M(q) and β of every world in one call
        self.y, self.qd, self.r = y0.copy(), np.zeros((W, n)), np.zeros((W, n))
        self.beta, self.w, self.res = np.zeros((W, n)), np.zeros((W, n)), np.zeros((W, n))
        self.M, self.M_prev = np.zeros((W, n, n)), np.zeros((W, n, n))
        self.p, self.p_prev = np.zeros((W, n, 1)), np.zeros((W, n, 1))
        self.model.dynamics(y0, self.qd, self.M_prev, self.beta)
        self.first = True
        self.out = ObserverOutput(self.y, self.qd, self.r, self.res)
        names = tuple(f"{self.name}.tau{j[1:]}" for j in nominal.joint_names)
        return ResidualSpec(names, np.eye(n, dtype=bool), "actuator")

    def update(self, t: float, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        self.qd *= self.a
        self.qd += (1.0 - self.a) / self.dt * (y - self.y)
        self.y[:] = y
        self.model.dynamics(y, self.qd, self.M, self.beta)
        np.matmul(self.M, self.qd[:, :, None], out=self.p)
        w = self.w  # the known side of the balance: τ − β + Ṁ q̇
        np.subtract(tau, self.beta, out=w)
        w += ((self.M - self.M_prev) @ self.qd[:, :, None])[:, :, 0] / self.dt
        if not self.first:  # no control period ends at the first tick
            self.r += self.alpha * ((self.p - self.p_prev)[:, :, 0] / self.dt - w - self.r)
        self.first = False
        np.abs(self.r, out=self.res)
        self.M, self.M_prev, self.p, self.p_prev = self.M_prev, self.M, self.p_prev, self.p
        return self.out
