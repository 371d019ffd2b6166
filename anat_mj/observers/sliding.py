"""Sliding-mode unknown-input observers: the super-twisting UIO of thesis §3.2
(``stw_uio``, eqs. 3.54–3.62) and the third-order observer of §4.3 (``stw_tosmo``,
eq. 4.18, implemented as Levant's recursive robust exact differentiator).

Both use the model at the *measured* position, a = M(y)⁻¹(τ − C(y, x̂2)x̂2 − G(y) − D x̂2)
(eq. 3.54's f̂(τ, x1, x̂2)), and integrate with explicit Euler, h = dt / substeps.
The unknown input z (acceleration units) gives Δτ̂ = M(y) z.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from anat_mj.config.params import per_joint, positive
from anat_mj.errors import ScenarioError
from anat_mj.observers.bank import BankObserver

__all__ = ["SuperTwistingTOSMO", "SuperTwistingUIO"]

#: Levant (2003), recursive differentiator of order 2: λ0, λ1, λ2.
LEVANT_COEFFICIENTS = (1.1, 1.5, 2.0)
#: Thesis §4.3: α0 = 1.1 f⁺, α1 = 1.5 f⁺^½, α2 = 1.9 f⁺^⅓.
THESIS_COEFFICIENTS = (1.1, 1.5, 1.9)
#: Default f⁺ per joint kind [m/s² or rad/s², or their rate for stw_tosmo]: lift, rotary.
_F_PLUS = {"stw_uio": (10.0, 100.0), "stw_tosmo": (20.0, 100.0)}


class _SlidingBase(BankObserver):
    reconstructs = True
    model_at_measurement = True

    def __init__(self, f_plus: float | Sequence[float] | None, *common: Any) -> None:
        super().__init__(*common)
        self._f_plus_given = f_plus
        if f_plus is not None:  # its shape against itself here, against n in reset
            per_joint(self.name, "f_plus", f_plus, np.size(f_plus))

    def _f_plus(self) -> np.ndarray:
        if self._f_plus_given is not None:
            return per_joint(self.name, "f_plus", self._f_plus_given, self.n)
        lift, rotary = _F_PLUS[self.name]
        f = np.full(self.n, rotary)
        if self.nominal.model.jnt_type[0] == 2:  # mjJNT_SLIDE: the lift
            f[0] = lift
        return f


class SuperTwistingUIO(_SlidingBase):
    """Super-twisting 2nd-order sliding-mode UIO (eqs. 3.54, 3.58, 3.61).

    Per joint, with e = y − x̂1:

        x̂1 ← x̂1 + h (x̂2 + λ |e|^½ sign e)          (z1, eq. 3.58)
        x̂2 ← x̂2 + h (a + α sign e)                  (z2, eq. 3.58)
        z̄  ← z̄ + (h / p)(α sign e − z̄)             (filter, eq. 3.61)

    z̄ → z2,eq = M⁻¹(Δτ − η) (eq. 3.60), so Δτ̂ = M(y) z̄.

    Args:
        f_plus: Bound f⁺ on the unknown acceleration |M⁻¹(Δτ − η)| [m/s² or rad/s²],
            scalar or per joint; gains α = 1.1 f⁺, λ = 1.5 f⁺^½ (Moreno–Levant).
            Default 10 (lift), 100 (rotary).
        filter_tau: The filter's time constant p [s]. Default 0.2.
        **common: Bank options; scheme defaults to ``"dos"``, residual to ``"fault"``.
    """

    name = "stw_uio"
    default_scheme = "dos"
    default_residual = "fault"

    def __init__(
        self,
        *,
        f_plus: float | Sequence[float] | None = None,
        filter_tau: float = 0.2,
        scheme: str | None = None,
        residual: str | None = None,
        substeps: int = 1,
        model_eval: str = "shared",
        qhat0: Sequence[float] | None = None,
        qdhat0: Sequence[float] | None = None,
    ) -> None:
        super().__init__(f_plus, scheme, residual, substeps, model_eval, qhat0, qdhat0)
        self.filter_tau = positive(self.name, "filter_tau", filter_tau)

    def _reset_law(self, n: int) -> None:
        if self.filter_tau < self.h:
            raise ScenarioError(
                f"stw_uio.filter_tau: expected >= the integration step {self.h:g} s, "
                f"got {self.filter_tau!r}"
            )
        f = self._f_plus()
        self.alpha = 1.1 * f
        self.lam = 1.5 * np.sqrt(f)
        # increments of (x̂1, x̂2, z̄) stacked in self._D, scaled by (h, h, h/p) at once
        h = np.full(n, self.h)
        self._H = self.full(np.stack([h, h, np.full(n, self.h / self.filter_tau)])[:, None], 3)
        self._lam, self._alpha = self.full(self.lam), self.full(self.alpha)  # no broadcast

    def _law_views(self) -> None:
        self._s = np.zeros_like(self.x1)
        self._tmp, self._acc_v, self._v = self._D  # views, made once

    def _integrate(self, y: np.ndarray) -> None:
        s, D, tmp, v = self._s, self._D, self._tmp, self._v
        np.sign(self.e, out=s)
        np.sqrt(self._abs_e, out=tmp)
        tmp *= s
        tmp *= self._lam
        tmp += self.x2  # x̂2 + λ|e|^½ sign e
        np.multiply(s, self._alpha, out=v)  # the switching term z2
        np.add(self.acc, v, out=self._acc_v)  # a + α sign e
        v -= self.z  # α sign e − z̄
        D *= self._H
        self._X += D


class SuperTwistingTOSMO(_SlidingBase):
    """Super-twisting third-order sliding-mode observer (eq. 4.18), in the form of
    Levant's recursive 2nd-order robust exact differentiator driven by the model.

    Per joint, with e = y − x̂1 and L = f⁺:

        σ  = λ2 L^⅓ |e|^⅔ sign e
        x̂1 ← x̂1 + h (x̂2 + σ)
        x̂2 ← x̂2 + h (a + ẑ + λ1 L^½ |σ|^½ sign e)
        ẑ  ← ẑ + h λ0 L sign e

    ẑ is continuous and reconstructs Δ + φ without a filter (eq. 4.22); Δτ̂ = M(y) ẑ.

    Args:
        f_plus: L, a bound on the *rate* |d/dt (Δ + φ)| [m/s³ or rad/s³] (Levant's
            condition; the thesis's eq. 4.20 bounds the magnitude), scalar or per
            joint. Default 20 (lift), 100 (rotary).
        coefficients: (λ0, λ1, λ2). Default Levant's (1.1, 1.5, 2.0); the thesis's
            §4.3 set is :data:`THESIS_COEFFICIENTS` (1.1, 1.5, 1.9).
        **common: Bank options; scheme defaults to ``"gos"``, residual to ``"output"``.
    """

    name = "stw_tosmo"
    default_scheme = "gos"
    default_residual = "output"

    def __init__(
        self,
        *,
        f_plus: float | Sequence[float] | None = None,
        coefficients: Sequence[float] = LEVANT_COEFFICIENTS,
        scheme: str | None = None,
        residual: str | None = None,
        substeps: int = 1,
        model_eval: str = "shared",
        qhat0: Sequence[float] | None = None,
        qdhat0: Sequence[float] | None = None,
    ) -> None:
        super().__init__(f_plus, scheme, residual, substeps, model_eval, qhat0, qdhat0)
        self.coefficients = tuple(per_joint(self.name, "coefficients", coefficients, 3))

    def _reset_law(self, n: int) -> None:
        L = self._f_plus()
        c0, c1, c2 = self.coefficients
        self.alpha0 = c0 * L
        self.alpha1 = c1 * np.sqrt(L)
        self.alpha2 = c2 * np.cbrt(L)
        # increments of (x̂1, x̂2, ẑ) stacked in self._D, scaled by (h, h, λ0 L h) at once
        h = np.full(n, self.h)
        self._H = self.full(np.stack([h, h, self.alpha0 * self.h])[:, None], 3)
        self._alpha1, self._alpha2 = self.full(self.alpha1), self.full(self.alpha2)

    def _law_views(self) -> None:
        self._sig, self._tmp, self._s = self._D  # views, made once
        self._D01 = self._D[:2]

    def _integrate(self, y: np.ndarray) -> None:
        D, sig, tmp, s = self._D, self._sig, self._tmp, self._s
        np.sign(self.e, out=s)
        np.power(self._abs_e, 2.0 / 3.0, out=sig)
        sig *= self._alpha2  # |σ|
        np.sqrt(sig, out=tmp)
        tmp *= self._alpha1
        self._D01 *= s  # σ, and λ1 L^½ |σ|^½ sign e
        tmp += self.acc
        tmp += self.z
        sig += self.x2
        D *= self._H  # (h (x̂2 + σ), h (a + ẑ + ...), h λ0 L sign e)
        self._X += D
