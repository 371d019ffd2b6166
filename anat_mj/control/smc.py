"""Conventional sliding-mode control: active SMC-FTC (eqs. 4.24–4.27) and passive SMC.

τ = u_eq + u_c + u_s with u_s = −M(q) ν sign(s) (eq. 4.26). The active variant
compensates the STW-TOSM estimate, u_c = −M ẑ_eq (eq. 4.25), so ν only has to
dominate the estimation error ε̄ (eq. 4.28); the passive one has u_c = 0 and ν must
dominate the whole unknown input Δ + φ.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from anat_mj.config.params import GainLike, broadcast_gain, check_gain
from anat_mj.control.ftc_common import EPSILON_BAR, GAIN_MARGIN, SlidingSurfaceController
from anat_mj.stages import ControlInput

__all__ = ["SMC", "SMCFTC"]


class SMCFTC(SlidingSurfaceController):
    """Active SMC-FTC, eqs. 4.24–4.27.

    Args:
        lam: λ of s = ė + λe [1/s]. Default 5.
        nu: ν, the switching gain [rad/s² or m/s²], scalar or per joint. Default
            1.5 ε̄ = 2.1 (eq. 4.28 needs ν > ε̄; ε̄ measured, docs/control.md).
        compensation: ``"always"`` (eq. 4.25) or ``"isolated"``.
        fhat_source: Which FDI bank's f̂ is compensated (the observer type), e.g.
            ``stw_tosmo`` or ``momentum``; default: the first actuator bank.
    """

    name = "smc_ftc"
    active = True

    def __init__(
        self,
        *,
        lam: GainLike = 5.0,
        nu: GainLike = GAIN_MARGIN * EPSILON_BAR,
        compensation: str = "always",
        fhat_source: str | None = None,
    ) -> None:
        super().__init__(lam=lam, compensation=compensation, fhat_source=fhat_source)
        self._nu = check_gain(self.name, "nu", nu)

    def _reset_law(self, n: int) -> None:
        self.nu = broadcast_gain(self.name, "nu", self._nu, n)

    state_fields: ClassVar[dict[str, type]] = {
        **SlidingSurfaceController.state_fields,
        "_sign": float,
    }

    def _switching(self, u: ControlInput) -> np.ndarray:
        np.sign(self.s, out=self._sign)
        np.multiply(self.nu, self._sign, out=self._us)
        return self._us


class SMC(SMCFTC):
    """Passive SMC: the same law with u_c = 0 (no FDI information, table 2.1).

    ν must bound the whole unknown input; default 20.
    """

    name = "smc"
    active = False

    def __init__(self, *, lam: GainLike = 5.0, nu: GainLike = 20.0) -> None:
        super().__init__(lam=lam, nu=nu)
