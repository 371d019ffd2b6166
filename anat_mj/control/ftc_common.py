"""Shared pieces of the controllers: the world axis of every one, and the sliding
surface, u_eq and u_c of the model-based SMC and STW-SOSM.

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
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.stages import ControlInput, Controller, lift_input, world_axis

__all__ = ["SlidingSurfaceController", "WorldAxisController", "check_fhat_source_name"]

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


class WorldAxisController(Controller):
    """A controller whose ``reset`` takes the worlds, or one NominalModel (``compute``
    then takes and returns ``(n,)`` arrays, :func:`~anat_mj.stages.world_axis`)."""

    def _worlds(self, nominal: NominalStack | NominalModel) -> NominalStack:
        stack, self._single = world_axis(nominal)
        self.nominal = stack
        self.tau = np.zeros((stack.W, stack.n))  # the last torque [N or N·m]
        self._tau1 = self.tau[0]  # one world's torque, outside the loop
        return stack

    def compute(self, u: ControlInput) -> np.ndarray:
        if self._single:
            self._compute(lift_input(u))
            return self._tau1
        return self._compute(u)

    def _compute(self, u: ControlInput) -> np.ndarray:
        """(W, n) torque of every world, into ``tau`` (subclasses)."""
        raise NotImplementedError


class SlidingSurfaceController(WorldAxisController):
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

    def reset(self, nominal: NominalStack | NominalModel) -> None:
        stack = self._worlds(nominal)
        W, n = stack.W, stack.n
        self.n = n
        self.dt = stack.dt
        self.limit = stack.torque_limit.copy()  # (W, n) [N or N·m]
        self.lam = broadcast_gain(self.name, "lam", self._lam, n)
        for key, dtype in self.state_fields.items():
            setattr(self, key, np.zeros((W, n), dtype))
        self._one_world = W == 1
        self._eval = stack.evaluator()
        self._M = np.zeros((W, n, n))  # M(q) of every world at this tick
        self._h = np.zeros((W, n))
        self._change = np.zeros((W, n), bool)
        self._any = np.zeros(W, bool)
        self._reset_law(n)

    #: The per-tick (W, n) arrays (attribute name → dtype); ``_us`` is u_s / (−M), the
    #: switching law in acceleration units. Laws add theirs.
    state_fields: ClassVar[dict[str, type]] = {
        "e": float,
        "edot": float,
        "s": float,
        "_acc": float,
        "_us": float,
        "u_c": float,
        "_accommodated": bool,
    }

    def _reset_law(self, n: int) -> None:
        """Per-law gains (subclasses)."""

    def _surface(self, u: ControlInput) -> None:
        ref = u.reference
        np.subtract(u.q, ref.q, out=self.e)
        np.subtract(u.qd, ref.qd, out=self.edot)
        np.multiply(self.lam, self.e, out=self.s)
        self.s += self.edot

    def _switching(self, u: ControlInput) -> np.ndarray:
        """(W, n) v with u_s = −M v [rad/s² or m/s²] (subclasses)."""
        raise NotImplementedError

    def _compute(self, u: ControlInput) -> np.ndarray:
        self._surface(u)
        self._eval.dynamics(u.q, u.qd, self._M, self._h)
        if self.active and self.compensation == "isolated":
            self._switch_compensation(u)
        acc = self._acc
        np.multiply(self.lam, self.edot, out=acc)
        np.subtract(u.reference.qdd, acc, out=acc)  # q̈_d − λ ė
        acc -= self._switching(u)  # + u_s / M
        # numpy's stacked matmul: each world's dgemv, as np.dot (tests/test_evaluate.py);
        # one world's is cheaper as np.dot itself
        if self._one_world:
            np.dot(self._M[0], acc[0], out=self._tau1)
        else:
            np.matmul(self._M, acc[:, :, None], out=self.tau[:, :, None])
        self.tau += self._h
        if self.active:
            np.negative(u.fhat, out=self.u_c)
            if self.compensation == "isolated":
                self.u_c *= u.accommodate
            self.tau += self.u_c
        self._after(u)
        return self.tau

    def _switch_compensation(self, u: ControlInput) -> None:
        # u_c switched on or off for a joint (rare): the hook for those worlds only
        np.not_equal(u.accommodate, self._accommodated, out=self._change)
        np.logical_or.reduce(self._change, axis=1, out=self._any)
        if not np.count_nonzero(self._any):
            return
        for w in np.flatnonzero(self._any):
            now, before = u.accommodate[w], self._accommodated[w]
            # switched on, or off (the supervisor's guard undid the compensation)
            for joints, on in ((now & ~before, True), (before & ~now, False)):
                if joints.any():
                    self._compensation_switched(u, int(w), joints, on=on)
            before[...] = now

    def _compensation_switched(
        self, u: ControlInput, world: int, joints: np.ndarray, *, on: bool
    ) -> None:
        """Hook when u_c is switched on (or off) for ``joints`` ((n,) bool) of ``world``
        (``isolated`` mode): a law with an integrator hands the fault over between u_c
        and itself."""

    def _after(self, u: ControlInput) -> None:
        """Hook after τ is formed (anti-windup of the STW integrator)."""
