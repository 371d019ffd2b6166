"""Super-twisting second-order sliding mode: active STW-SOSM-FTC (eqs. 4.29–4.31)
and its passive variant.

    u_s = −M(q) (k1 |s|^½ sign s − z2),   ż2 = −k2 sign s          (eq. 4.30)
    ṡ  = −k1 |s|^½ sign s + z2 + ρ,       |ρ| ≤ ε̄                   (eq. 4.31)

so z2 → −ρ when ρ is constant, and the discontinuity sits under the integral: the
torque is continuous and chatters far less than eq. 4.26's ν sign(s).

Gains satisfy eq. 4.32, k1 > 2ε̄ and k2 > k1 ε̄ (5k1 + 4ε̄)/(2k1 − 4ε̄), for ε̄ the
measured bound of the STW-TOSM estimation error (docs/control.md, "Measuring ε̄").

Anti-windup: the runner clips τ to the torque limits; z2 is held while its next
increment would push a saturated actuator further out (conditional integration), so
z2 stays bounded during saturation.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from anat_mj.config.params import GainLike, broadcast_gain, check_gain
from anat_mj.control.ftc_common import EPSILON_BAR, GAIN_MARGIN, SlidingSurfaceController
from anat_mj.errors import ScenarioError
from anat_mj.stages import ControlInput

__all__ = ["STWSOSM", "STWSOSMFTC", "check_eq432", "eq432_gains", "eq432_k2_bound"]


def eq432_k2_bound(k1: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """The right-hand side of eq. 4.32's k2 condition (needs k1 > 2ε̄)."""
    return k1 * eps * (5 * k1 + 4 * eps) / (2 * k1 - 4 * eps)


def eq432_gains(eps_bar: float | np.ndarray, margin: float = GAIN_MARGIN) -> tuple:
    """(k1, k2) satisfying eq. 4.32 with a margin: k1 = 2·margin·ε̄,
    k2 = margin·k1 ε̄ (5k1 + 4ε̄)/(2k1 − 4ε̄).

    Args:
        eps_bar: ε̄ [rad/s²], scalar or per joint, > 0.
        margin: > 1.
    """
    eps = np.asarray(eps_bar, dtype=float)
    k1 = 2.0 * margin * eps
    return k1, margin * eq432_k2_bound(k1, eps)


def check_eq432(owner: str, k1: np.ndarray, k2: np.ndarray, eps: np.ndarray) -> None:
    """Raise ScenarioError unless (k1, k2) satisfy eq. 4.32 for ε̄ on every joint."""
    bad_k1 = ~(k1 > 2 * eps)
    if bad_k1.any():
        raise ScenarioError(
            f"{owner}.k1: expected k1 > 2·epsilon_bar = {(2 * eps).tolist()} (eq. 4.32), "
            f"got {k1.tolist()}"
        )
    bound = eq432_k2_bound(k1, eps)
    if not (k2 > bound).all():
        raise ScenarioError(
            f"{owner}.k2: expected k2 > k1·ε̄(5k1 + 4ε̄)/(2k1 − 4ε̄) = {bound.tolist()} "
            f"(eq. 4.32), got {k2.tolist()}"
        )


class STWSOSMFTC(SlidingSurfaceController):
    """Active STW-SOSM-FTC, eqs. 4.29–4.31, with u_c = −M ẑ_eq (eq. 4.25).

    Args:
        lam: λ of s = ė + λe [1/s]. Default 5.
        epsilon_bar: ε̄, the bound of ρ in eq. 4.31 [rad/s² or m/s²], scalar or per
            joint. Default :data:`EPSILON_BAR` (measured, docs/control.md).
        k1: [(rad/s)^½/s]; default from :func:`eq432_gains`.
        k2: [rad/s³]; default from :func:`eq432_gains`. Given gains are checked
            against eq. 4.32 for ``epsilon_bar``.
        compensation: ``"always"`` (eq. 4.25) or ``"isolated"``.
        fhat_source: Which FDI bank's f̂ is compensated (the observer type), e.g.
            ``stw_tosmo`` or ``momentum``; default: the first actuator bank.
        anti_windup: Conditional integration of z2 at the torque limit. Default true.
    """

    name = "stw_sosm_ftc"
    active = True

    def __init__(
        self,
        *,
        lam: GainLike = 5.0,
        epsilon_bar: GainLike = EPSILON_BAR,
        k1: GainLike | None = None,
        k2: GainLike | None = None,
        compensation: str = "always",
        anti_windup: bool = True,
        fhat_source: str | None = None,
    ) -> None:
        super().__init__(lam=lam, compensation=compensation, fhat_source=fhat_source)
        self._eps = check_gain(self.name, "epsilon_bar", epsilon_bar)
        self._k1 = None if k1 is None else check_gain(self.name, "k1", k1)
        self._k2 = None if k2 is None else check_gain(self.name, "k2", k2)
        if not isinstance(anti_windup, bool):
            raise ScenarioError(
                f"{self.name}.anti_windup: expected true or false, got {anti_windup!r}"
            )
        self.anti_windup = anti_windup
        if (k1 is None) != (k2 is None):
            raise ScenarioError(
                f"{self.name}: give both k1 and k2, or neither; got k1={k1!r}, k2={k2!r}"
            )
        if k1 is not None:  # scalar/len-matched check now; per-joint after reset
            e, a, b = np.broadcast_arrays(
                np.asarray(epsilon_bar, float), np.asarray(k1, float), np.asarray(k2, float)
            )
            check_eq432(self.name, np.atleast_1d(a), np.atleast_1d(b), np.atleast_1d(e))

    def _reset_law(self, n: int) -> None:
        eps = broadcast_gain(self.name, "epsilon_bar", self._eps, n)
        if self._k1 is None:
            self.k1, self.k2 = eq432_gains(eps)
        else:
            self.k1 = broadcast_gain(self.name, "k1", self._k1, n)
            self.k2 = broadcast_gain(self.name, "k2", self._k2, n)
        check_eq432(self.name, self.k1, self.k2, eps)
        self.epsilon_bar = eps
        self._hold = np.zeros(self.nominal.W, bool)

    state_fields: ClassVar[dict[str, type]] = {
        **SlidingSurfaceController.state_fields,
        "z2": float,
        "_sign": float,
        "_root": float,
        "_dz": float,
        "_push": bool,
        "_dtau": float,
    }

    def _switching(self, u: ControlInput) -> np.ndarray:
        np.sign(self.s, out=self._sign)
        np.abs(self.s, out=self._root)
        np.sqrt(self._root, out=self._root)
        np.multiply(self.k1, self._root, out=self._us)
        self._us *= self._sign
        self._us -= self.z2
        return self._us

    def _compensation_switched(
        self, u: ControlInput, world: int, joints: np.ndarray, *, on: bool
    ) -> None:
        # Bumpless transfer: by the time an actuator fault is isolated, the integrator
        # z2 has absorbed much of it. Switching u_c = −f̂ on on top of it would
        # compensate twice; moving f̂ into z2's coordinates (z2 += M⁻¹ f̂ on that joint)
        # keeps τ continuous, and from then on f̂ carries the fault and z2 only what f̂
        # misses. Switched off (the guard undid it), f̂ goes back into z2 the same way.
        # (Moving only the part z2 had absorbed measured worse on q4.)
        dtau = self._dtau[world]
        np.multiply(u.fhat[world], joints, out=dtau)
        step = np.linalg.solve(self._M[world], dtau)
        self.z2[world] += step if on else -step

    def _after(self, u: ControlInput) -> None:
        # z2 enters τ as +M z2, so its increment dz = −k2 sign(s) dt moves τ by M dz.
        # Conditional integration, MIMO: if that move pushes any saturated actuator
        # further out, hold the whole z2 this tick. Per-joint freezing is not enough:
        # through M's coupling the free joints' z2 would wind up against the frozen one.
        # A world that ended keeps its z2.
        dz = self._dz
        np.multiply(self.k2, self._sign, out=dz)
        dz *= -self.dt
        active = self.nominal.active
        saturated = False
        if self.anti_windup:
            np.greater_equal(np.abs(self.tau), self.limit, out=self._push)
            saturated = np.count_nonzero(self._push) > 0  # a C count: .any() costs 3x
        if not saturated and np.count_nonzero(active) == active.size:  # every z2 integrates
            self.z2 += dz
            return
        hold = self._hold
        np.logical_not(active, out=hold)
        if saturated:
            for w in np.flatnonzero(self._push.any(axis=1)).tolist():
                if hold[w]:
                    continue
                dtau, push = self._dtau[w], self._push[w]
                np.dot(self._M[w], dz[w], out=dtau)
                dtau *= self.tau[w]
                hold[w] = bool((dtau[push] > 0).any())
        if np.count_nonzero(hold):
            np.add(self.z2, dz, out=self.z2, where=~hold[:, None])
        else:
            self.z2 += dz


class STWSOSM(STWSOSMFTC):
    """Passive STW-SOSM: eq. 4.30 with u_c = 0 (no FDI information, table 2.1).

    ρ is then the whole unknown input Δ + φ, so ε̄ must bound it; default 10.
    """

    name = "stw_sosm"
    active = False

    def __init__(
        self,
        *,
        lam: GainLike = 5.0,
        epsilon_bar: GainLike = 10.0,
        k1: GainLike | None = None,
        k2: GainLike | None = None,
        anti_windup: bool = True,
    ) -> None:
        super().__init__(lam=lam, epsilon_bar=epsilon_bar, k1=k1, k2=k2, anti_windup=anti_windup)
