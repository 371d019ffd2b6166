"""Shared pieces of the model-based controllers (computed torque, SMC, STW-SOSM).

Sign convention (docs/control.md): the thesis's chapter-4 error, e = q − q_d and
ė = q̂̇ − q̇_d (eq. 4.27 has −λ(x̂2 − ẋ_d)), so the sliding surface s = ė + λe is
driven to zero by a *negative* switching term. PD (eq. 3.36) keeps e = q_d − q.

Per-joint gains are given as a scalar or one value per joint and validated in
``__init__`` against ScenarioError (the key named), then broadcast in ``reset``
once the number of joints is known.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from anat_mj.config.params import (
    GainLike,
    ParameterError,
    broadcast_gain,
    check_choice,
    check_gain,
)
from anat_mj.loop.stacking import StackableState
from anat_mj.stages import ControlInput, Controller
from anat_mj.model.nominal import NominalModel

#: ε̄, the bound of the STW-TOSM estimation error |(Δ + φ) − ẑ_eq| [rad/s² or m/s²],
#: measured on ch4_ftc_stw_sosm_ftc_free.yaml, seeds 7–9 (docs/control.md): the max over
#: joints and ticks after 2 s was 1.32 rad/s² (q5); rounded up.
EPSILON_BAR = 1.4
#: Margin of the default gains over their bounds (eq. 4.28's ν > ε̄, eq. 4.32).
GAIN_MARGIN = 1.5

#: How the active controllers use the observer's estimate fhat (u_c of eq. 4.25).
COMPENSATION_MODES = ("always", "isolated")


def check_fhat_source_name(owner: str, value: object) -> str | None:
    """``fhat_source``: None or an observer type name (checked against the scenario's
    banks at validation)."""
    if value is not None and (not isinstance(value, str) or not value):
        raise ParameterError(f"{owner}.fhat_source: expected an observer type name, got {value!r}")
    return value


class SlidingSurfaceController(StackableState, Controller):
    """Base of the sliding-mode controllers: surface, u_eq and u_c.

    Per tick, with M = M(q), h = C(q, q̂̇)q̂̇ + G(q) + D q̂̇ of the nominal model at the
    position feedback q and the observer's velocity q̂̇ (no velocity measurement, §4.6):

        e = q − q_d,  ė = q̂̇ − q̇_d,  s = ė + λ e
        u_eq = M (q̈_d − λ ė) + h                       (eq. 4.27)
        u_c  = −f̂ = −M(y) ẑ_eq   (active variants)        (eq. 4.25)

    and τ = u_eq + u_c + u_s with u_s from the subclass (eq. 4.26 or 4.30).

    Args:
        lam: λ of the surface [1/s], scalar or per joint.
        compensation: ``"always"``: u_c = −f̂ on every joint from t = 0 (eq. 4.25:
            ẑ_eq reconstructs Δ + φ, uncertainty included); ``"isolated"``: only on
            joints the supervisor marked for accommodation. Ignored when passive.
        fhat_source: The observer type of the FDI bank whose f̂ is compensated
            (``stw_tosmo``, ``momentum``, …); None: the first bank that isolates
            actuator faults, else the first bank.
    """

    #: Passive variants (table 2.1) set this False: no FDI information used.
    active: bool = True
    name: str = "sliding"

    def __init__(
        self, *, lam: GainLike = 5.0, compensation: str = "always", fhat_source: str | None = None
    ) -> None:
        self._lam = check_gain(self.name, "lam", lam)
        self.compensation = check_choice(
            self.name, "compensation", compensation, COMPENSATION_MODES
        )
        self.fhat_source = check_fhat_source_name(self.name, fhat_source)

    @property
    def fault_compensation(self) -> str:  # type: ignore[override]
        return self.compensation if self.active else "passive"

    def reset(self, nominal: NominalModel) -> None:
        n = nominal.n
        self.nominal = nominal
        self.n = n
        self.dt = nominal.dt
        self.limit = nominal.torque_limit.copy()
        self.lam = broadcast_gain(self.name, "lam", self._lam, n)
        self._fresh_state()
        self._reset_law(n)

    #: The per-tick arrays (attribute name → dtype); ``_us`` is u_s / (−M), the
    #: switching law in acceleration units. Laws add theirs.
    state_fields: ClassVar[dict[str, type]] = {
        "e": float,
        "edot": float,
        "s": float,
        "_acc": float,
        "_us": float,
        "tau": float,
        "u_c": float,
        "_accommodated": bool,
    }
    #: Per-joint gains, stacked over the worlds of a batch (anat_mj.loop.stacked).
    stacked_gains: ClassVar[tuple[str, ...]] = ("lam", "limit")

    def _state_size(self) -> int:
        return self.n

    def _reset_law(self, n: int) -> None:
        """Per-law gains (subclasses)."""

    def _surface(self, u: ControlInput) -> None:
        ref = u.reference
        np.subtract(u.q, ref.q, out=self.e)
        np.subtract(u.qd, ref.qd, out=self.edot)
        np.multiply(self.lam, self.e, out=self.s)
        self.s += self.edot

    def _switching(self, u: ControlInput) -> np.ndarray:
        """v with u_s = −M v [rad/s² or m/s²] (subclasses)."""
        raise NotImplementedError

    def compute(self, u: ControlInput) -> np.ndarray:
        self._surface(u)
        M, h = self.nominal.dynamics(u.q, u.qd)
        self._M = M  # the nominal model's buffer, valid until its next call
        if self.active and self.compensation == "isolated":
            switched_on = u.accommodate & ~self._accommodated
            if switched_on.any():
                self._compensation_switched(u, switched_on, on=True)
            switched_off = self._accommodated & ~u.accommodate
            if switched_off.any():  # the supervisor's guard undid the compensation
                self._compensation_switched(u, switched_off, on=False)
            np.copyto(self._accommodated, u.accommodate)
        acc = self._acc
        np.multiply(self.lam, self.edot, out=acc)
        np.subtract(u.reference.qdd, acc, out=acc)  # q̈_d − λ ė
        acc -= self._switching(u)  # + u_s / M
        np.dot(M, acc, out=self.tau)
        self.tau += h
        if self.active:
            np.negative(u.fhat, out=self.u_c)
            if self.compensation == "isolated":
                self.u_c *= u.accommodate
            self.tau += self.u_c
        self._after(u)
        return self.tau

    def _compensation_switched(self, u: ControlInput, joints: np.ndarray, *, on: bool) -> None:
        """Hook when u_c is switched on (or off) for ``joints`` ((n,) bool; ``isolated``
        mode): a law with an integrator hands the fault over between u_c and itself."""

    def _after(self, u: ControlInput) -> None:
        """Hook after τ is formed (anti-windup of the STW integrator)."""
