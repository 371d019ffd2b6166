"""High-gain observers of thesis §3.1: eigenvalue assignment (``hgo``, eqs. 3.13–3.27)
and the exponential observer (``hgo_exp``, eqs. 3.32–3.35).

Per joint j, with e_j = y_j − x̂1_j and the nominal model's acceleration
a(x̂) = M(x̂1)⁻¹(τ − C(x̂)x̂2 − G(x̂1) − D x̂2) (the thesis's f(x̂) + g(x̂)u):

    x̂1_j ← x̂1_j + h (x̂2_j + k1 e_j)
    x̂2_j ← x̂2_j + h (a_j + k2 e_j)

(explicit Euler, h = dt / substeps, a held over the control period). ``hgo``:
(k1, k2) = (K1 / T, K2 / T²), K = Vandermonde gains for λ = (−w, −w²), poles −w/T, −w²/T.
``hgo_exp``: (k1, k2) = S_θ⁻¹Cᵀ = (2θ, θ²), a double pole at −θ.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from anat_mj.config.params import positive
from anat_mj.errors import ScenarioError
from anat_mj.observers.bank import BankObserver
from anat_mj.observers.gains import exp_hgo_gain, hgo_scaled_gains

__all__ = ["ExponentialHighGainObserver", "HighGainObserver"]


def _check_euler(owner: str, gains: np.ndarray, h: float) -> None:
    """Explicit Euler of the linear error dynamics must be stable: every pole p of
    s² + k1 s + k2 needs |1 + h p| < 1."""
    poles = np.roots([1.0, gains[0], gains[1]])
    if np.any(np.abs(1 + h * poles) >= 1):
        raise ScenarioError(
            f"{owner}: poles {np.round(poles, 1).tolist()} 1/s are unstable under explicit "
            f"Euler at h = {h:g} s; expected |1 + h·p| < 1: raise substeps or lower the gain"
        )


class HighGainObserver(BankObserver):
    """High-gain observer with eigenvalue assignment λ_j = −w^j (eqs. 3.13–3.27).

    Args:
        w: Eigenvalue spread, > 0 and ≠ 1 (eq. 3.26). Default 2.
        T: High-gain parameter in (0, 1) (eq. 3.13); poles at −w^j / T. Default 0.05.
        **kw: Common bank options (:class:`~anat_mj.observers.bank.BankObserver`);
            scheme defaults to ``"dos"``.
    """

    name = "hgo"
    default_scheme = "dos"

    def __init__(
        self,
        *,
        w: float = 2.0,
        T: float = 0.05,
        scheme: str | None = None,
        residual: str | None = None,
        substeps: int = 1,
        model_eval: str = "per_observer",
        qhat0: Sequence[float] | None = None,
        qdhat0: Sequence[float] | None = None,
    ) -> None:
        super().__init__(scheme, residual, substeps, model_eval, qhat0, qdhat0)
        self.w = positive(self.name, "w", w)
        if isinstance(T, bool) or not isinstance(T, (int, float)) or not 0 < T < 1:
            raise ScenarioError(f"hgo.T: expected a number in (0, 1), got {T!r}")
        self.T = float(T)
        self.gains = hgo_scaled_gains(self.w, self.T, order=2)

    def _reset_law(self, n: int) -> None:
        _check_euler(self.name, self.gains, self.h)
        self._k1, self._k2 = float(self.gains[0]), float(self.gains[1])

    def _law_views(self) -> None:
        self._tmp, self._de = self._D[0], self._D[1]  # increments of (x̂1, x̂2): views
        self._D01 = self._D[:2]

    def _integrate(self, y: np.ndarray) -> None:
        e, tmp, de = self.e, self._tmp, self._de
        np.multiply(e, self._k1, out=tmp)
        tmp += self.x2
        np.multiply(e, self._k2, out=de)
        de += self.acc
        self._D01 *= self.h
        self._X12 += self._D01


class ExponentialHighGainObserver(HighGainObserver):
    """Exponential high-gain observer (eqs. 3.32–3.35): gain S_θ⁻¹Cᵀ, S_θ from eq. 3.33.

    Args:
        theta: Tuning parameter θ > 0 [1/s]; both poles at −θ. Default 40.
        **kw: Common bank options; scheme defaults to ``"dos"``.
    """

    name = "hgo_exp"

    def __init__(
        self,
        *,
        theta: float = 40.0,
        scheme: str | None = None,
        residual: str | None = None,
        substeps: int = 1,
        model_eval: str = "per_observer",
        qhat0: Sequence[float] | None = None,
        qdhat0: Sequence[float] | None = None,
    ) -> None:
        BankObserver.__init__(self, scheme, residual, substeps, model_eval, qhat0, qdhat0)
        self.theta = theta
        self.gains = exp_hgo_gain(theta, order=2)
