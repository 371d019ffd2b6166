"""Stages of a lockstep batch advanced over a world axis (issue 16).

A batch (anat_mj.loop.batch) keeps one stage object per world, as a single run does.
Where the worlds' stages are of one kind and shape (:meth:`BankObserver.stack_key`),
their per-tick state is moved into one stacked array with a world axis, each world's
object keeps views of its slice, and one call advances every world:

- :class:`StackedBank`: the observer banks (``hgo``, ``hgo_exp``, ``stw_uio``,
  ``stw_tosmo``; DOS and GOS). The law's own ``_innovation`` and ``_integrate`` run on
  the (W, B, n) stack, so the arithmetic is the same element by element; only the
  nominal-model evaluation (one MuJoCo call chain per world) and the f̂ product stay
  per world.
- :class:`StackedSliding`: the sliding-mode controllers (``smc``, ``smc_ftc``,
  ``stw_sosm``, ``stw_sosm_ftc``).
- :class:`StackedPD`: the PD controllers.
- :class:`StackedDetectors`: the threshold detectors. The common tick, every residual
  at or below its threshold in a quiet detector, is one comparison over (W, r); a
  world with anything to do runs its own detector's update.

Whatever is not stacked (other stage types, a plug-in ``module:Class``) runs per
world, as in a single run. Because every world's objects see their own state through
the views, a per-world call (the supervisor's ``remap_sensor``, say) acts on the stack.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from anat_mj.control.ftc_common import SlidingSurfaceController
from anat_mj.control.pd import PDController
from anat_mj.control.stw_sosm import STWSOSMFTC
from anat_mj.fdi.detector import ThresholdDetector
from anat_mj.loop.stages import ControlInput, Decision
from anat_mj.observers.bank import BankObserver, clip_ufunc, world_state

__all__ = [
    "StackedBank",
    "StackedDetectors",
    "StackedPD",
    "StackedSliding",
    "controller_stack_key",
    "stackable_banks",
    "stackable_controllers",
    "stackable_detectors",
]


def stackable_banks(observers: Sequence[object]) -> bool:
    """Whether one bank per world can be advanced as one :class:`StackedBank`."""
    if len(observers) < 2 or not all(isinstance(o, BankObserver) for o in observers):
        return False
    key = observers[0].stack_key()  # type: ignore[attr-defined]
    return all(o.stack_key() == key for o in observers[1:])  # type: ignore[attr-defined]


class StackedBank:
    """W worlds' banks of one kind, advanced in one update.

    Args:
        banks: One reset :class:`BankObserver` per world (:func:`stackable_banks`).
            Their state moves into the stack; each keeps views of its slice.
    """

    def __init__(self, banks: Sequence[BankObserver]) -> None:
        self.banks = list(banks)
        first = self.banks[0]
        W, B = len(self.banks), first.B
        self.W, self.B, self.n = W, B, first.n
        state = first.state_arrays(W)
        for w, bank in enumerate(self.banks):
            bank._bind(world_state(state, w))
        # a stand-in of the law over the whole stack: its methods run on (W, B, n)
        self.stack = stack = copy.copy(first)
        stack._state = None
        stack._bind(state)
        for name, axis in type(first).stacked_gains.items():
            setattr(stack, name, np.stack([getattr(b, name) for b in self.banks], axis=axis))
        self.Y = np.zeros((W, 1, self.n))  # the readings, broadcast over each world's bank
        self.tau = np.zeros((W, self.n))
        self._x1_own = stack.x1.reshape(W, -1)[:, :: self.n + 1] if B > 1 else None
        self._wtmp2 = np.zeros((2, W, B, self.n))
        self._w2 = first._w2[:, None]  # (2, 1, B, n): the fusion weights, every world
        self.active = [True] * W

    def freeze(self, w: int) -> None:
        """World w has ended: its state is zeroed and no longer advanced per world (the
        stacked arithmetic on its zeros stays finite)."""
        self.active[w] = False
        stack = self.stack
        for arr in (stack._X, stack._D, stack._fused):
            arr[:, w] = 0.0
        for arr in (stack.e, stack._abs_e, stack.acc, self.Y, self.tau):
            arr[w] = 0.0

    def update(self, readings: Sequence[np.ndarray], torques: Sequence[np.ndarray]) -> None:
        """Advance every world by one control period; each bank's output (its
        ``_output``, views of the stack) then holds the world's estimates.

        Args:
            readings: W (n,) corrected readings [m or rad].
            torques: W (n,) commanded torques of the last period [N or N·m].
        """
        Y, stack, banks, active = self.Y, self.stack, self.banks, self.active
        for w, (y, tau) in enumerate(zip(readings, torques, strict=True)):
            if active[w]:
                Y[w, 0] = y
                self.tau[w] = tau
        stack._innovation(Y)
        if self.B == 1:
            np.copyto(stack.residuals, stack._abs_e[:, 0])
        else:
            np.maximum.reduce(stack._abs_e, axis=2, out=stack.residuals)  # each member's worst
        for w, bank in enumerate(banks):
            if active[w]:
                bank._model(Y[w, 0], self.tau[w])
        for i in range(stack.substeps):
            if i:
                stack._innovation(Y)
            stack._integrate(Y)
        if self.B > 1:
            clip_ufunc(stack._X12, stack._clip_lo, stack._clip_hi, out=stack._X12)
        self._fuse()
        if stack.residual_kind == "fault":
            np.abs(stack.fhat, out=stack.residuals)

    def _fuse(self) -> None:
        stack = self.stack
        if self.B == 1:
            np.copyto(stack.qhat, stack.x1[:, 0])
            np.copyto(stack.qdhat, stack.x2[:, 0])
            zf = stack.z[:, 0]
        else:
            np.copyto(stack.qhat, self._x1_own)
            np.multiply(stack._X23, self._w2, out=self._wtmp2)
            np.add.reduce(self._wtmp2, axis=2, out=stack._fused)
            zf = stack._fused[1]
        if not stack.reconstructs:
            return
        for w, bank in enumerate(self.banks):
            if not self.active[w]:
                continue
            if bank._single:
                bank._eval.mul_m(zf[w], bank.fhat)
            else:
                np.dot(bank.nominal.mass_matrix(self.Y[w, 0]), zf[w], out=bank.fhat)


def stackable_detectors(detectors: Sequence[object]) -> bool:
    """Whether one detector per world can run as :class:`StackedDetectors`."""
    if len(detectors) < 2 or not all(type(d) is ThresholdDetector for d in detectors):
        return False
    shapes = {d.thresholds.shape for d in detectors}  # type: ignore[attr-defined]
    return len(shapes) == 1


class StackedDetectors:
    """W worlds' threshold detectors, their counters and peaks in one (W, r) stack.

    ThresholdDetector.update's element-wise arithmetic (counters, alarms, run peaks)
    runs once for every world: it leaves a quiet detector (all state zero, every
    residual at or below its threshold) and one before its startup unchanged, so
    nothing is masked. What is per world stays per world: the isolation before an
    episode is isolated, the identification, the end of an episode.

    Args:
        detectors: One reset :class:`ThresholdDetector` per world.
    """

    def __init__(self, detectors: Sequence[ThresholdDetector]) -> None:
        self.detectors = list(detectors)
        self.thresholds = np.stack([d.thresholds for d in self.detectors])
        W, r = self.thresholds.shape
        self.stack = state = self.detectors[0].state_arrays(W)
        for w, det in enumerate(self.detectors):
            det._bind({key: arr[w] for key, arr in state.items()})
        self.need = np.array([[d._need] for d in self.detectors])
        self.residuals = np.zeros((W, r))
        self._below = np.zeros((W, r), bool)
        self._all_below = np.zeros(W, bool)
        self._general = np.zeros(W, bool)

    def update(self, t: float, outputs: Sequence, active: Sequence[bool]) -> list[Decision | None]:
        """Each active world's decision at t [s], as its detector's ``update`` gives it
        (None for a world that has ended)."""
        res, st = self.residuals, self.stack
        for w, out in enumerate(outputs):
            res[w] = out.residuals
        np.less_equal(res, self.thresholds, out=self._below)
        np.logical_and.reduce(self._below, axis=1, out=self._all_below)
        general = self._general
        decisions: list[Decision | None] = [None] * len(self.detectors)
        for w, det in enumerate(self.detectors):
            general[w] = False
            if not active[w]:
                continue
            det._new = False
            if t < det.startup:
                decisions[w] = det._decision()
            elif not self._all_below[w]:
                general[w] = True
            elif det._quiet:  # nothing changes but an isolated actuator's magnitude
                if det.target == "actuator" and det.isolated is not None:
                    det._identify(outputs[w])
                decisions[w] = det._decision()
            else:  # the episode ends: the detector's own bookkeeping, state zeroed
                decisions[w] = det.update(t, outputs[w])
        if not general.any():
            return decisions
        # ThresholdDetector.update's general path over the stack (no-op on the others)
        above, count, run_peak, tmp = st["_above"], st["_count"], st["_run_peak"], st["_tmp"]
        np.greater(res, self.thresholds, out=above)
        above &= general[:, None]
        count += 1
        count *= above
        np.greater_equal(count, self.need, out=st["alarms"])
        np.greater(count, 1, out=st["_running"])
        run_peak *= st["_running"]
        np.multiply(res, above, out=tmp)
        np.maximum(run_peak, tmp, out=run_peak)
        for w in np.flatnonzero(general):
            det = self.detectors[w]
            det._quiet = False
            if not det._episode_isolated:
                det._isolate(t, res[w])
            det._identify(outputs[w])
            decisions[w] = det._decision()
        return decisions


def controller_stack_key(controller: object) -> tuple | None:
    """What controllers must share to run as one :class:`StackedSliding` or
    :class:`StackedPD` (None: not stackable): the sliding-mode family (``smc``,
    ``smc_ftc``, ``stw_sosm``, ``stw_sosm_ftc``) with the base's ``compute``, one
    class, compensation mode, joint count, control period and anti-windup setting; or
    ``pd`` with one gravity-compensation setting. Gains may differ."""
    c = controller
    if type(c) is PDController:
        return (PDController, c.gravity_compensation, c.kp.shape)
    if not isinstance(c, SlidingSurfaceController):
        return None
    if type(c).compute is not SlidingSurfaceController.compute:
        return None
    law = (c.anti_windup,) if isinstance(c, STWSOSMFTC) else ()
    return (type(c), c.active, c.compensation, c.n, c.dt, *law)


def stackable_controllers(controllers: Sequence[object]) -> bool:
    """Whether one controller per world can run as :class:`StackedSliding`."""
    if len(controllers) < 2:
        return False
    key = controller_stack_key(controllers[0])
    return key is not None and all(controller_stack_key(c) == key for c in controllers[1:])


class StackedSliding:
    """W worlds' sliding-mode controllers (one class), computed in one pass.

    The surface, the switching law, u_c and the integrator run on (W, n) arrays; the
    nominal model's M(q), h and τ = M (q̈_d − λė − v) + h stay per world (each world's
    own nominal model), as does every rare branch (the compensation switched on or off,
    the anti-windup test of a world at its torque limit), through the world's own
    controller on its views of the stack.

    Args:
        controllers: One reset controller per world (:func:`stackable_controllers`).
    """

    def __init__(self, controllers: Sequence[SlidingSurfaceController]) -> None:
        self.controllers = list(controllers)
        first = self.controllers[0]
        W, n = len(self.controllers), first.n
        state = first.state_arrays(W)
        for w, c in enumerate(self.controllers):
            c._bind({key: arr[w] for key, arr in state.items()})
        self.stack = stack = copy.copy(first)
        stack._state = None
        stack._bind(state)
        for name in type(first).stacked_gains:
            setattr(stack, name, np.stack([getattr(c, name) for c in self.controllers]))
        self._isolated = first.active and first.compensation == "isolated"
        self._windup = isinstance(first, STWSOSMFTC)
        self.inputs = {k: np.zeros((W, n)) for k in ("q", "qd", "fhat", "rq", "rqd", "rqdd")}
        self._accommodate = np.zeros((W, n), bool)
        self._h = np.zeros((W, n))
        self._M: list[np.ndarray | None] = [None] * W
        self._change = np.zeros((W, n), bool)
        self._any = np.zeros(W, bool)
        self._hold = np.zeros(W, bool)

    def torque(self, i: int) -> np.ndarray:
        """The i-th world's torque of the last :meth:`compute` [N or N·m]."""
        return self.controllers[i].tau

    def compute(self, inputs: Sequence[ControlInput | None]) -> None:
        """Every active world's torque into its controller's ``tau`` (a view of the
        stack), as ``controller.compute(u)`` gives it; None marks a world that ended."""
        st, ctrls, x = self.stack, self.controllers, self.inputs
        q, qd, fhat, rq, rqd, rqdd = (x[k] for k in ("q", "qd", "fhat", "rq", "rqd", "rqdd"))
        for w, u in enumerate(inputs):
            if u is None:
                continue
            q[w], qd[w], fhat[w] = u.q, u.qd, u.fhat
            ref = u.reference
            rq[w], rqd[w], rqdd[w] = ref.q, ref.qd, ref.qdd
            self._accommodate[w] = u.accommodate
        np.subtract(q, rq, out=st.e)
        np.subtract(qd, rqd, out=st.edot)
        np.multiply(st.lam, st.e, out=st.s)
        st.s += st.edot
        for w, (c, u) in enumerate(zip(ctrls, inputs, strict=True)):
            if u is None:
                continue
            M, h = c.nominal.dynamics(q[w], qd[w])
            c._M = self._M[w] = M  # the world's nominal buffer, valid until its next call
            self._h[w] = h
        if self._isolated:
            self._switch_compensation(inputs)
        acc = st._acc
        np.multiply(st.lam, st.edot, out=acc)
        np.subtract(rqdd, acc, out=acc)  # q̈_d − λ ė
        acc -= st._switching(None)  # + u_s / M (the laws read only their own arrays)
        for w, u in enumerate(inputs):
            if u is not None:
                np.dot(self._M[w], acc[w], out=st.tau[w])
        st.tau += self._h
        if st.active:
            np.negative(fhat, out=st.u_c)
            if self._isolated:
                st.u_c *= self._accommodate
            st.tau += st.u_c
        if self._windup:
            self._integrate(inputs)

    def _switch_compensation(self, inputs: Sequence[ControlInput | None]) -> None:
        # u_c switched on or off for a joint (rare): the world's own hook, then its flags
        np.not_equal(self._accommodate, self.stack._accommodated, out=self._change)
        np.logical_or.reduce(self._change, axis=1, out=self._any)
        for w in np.flatnonzero(self._any):
            u, c = inputs[w], self.controllers[w]
            if u is None:
                continue
            on = u.accommodate & ~c._accommodated
            if on.any():
                c._compensation_switched(u, on, on=True)
            off = c._accommodated & ~u.accommodate
            if off.any():
                c._compensation_switched(u, off, on=False)
            np.copyto(c._accommodated, u.accommodate)

    def _integrate(self, inputs: Sequence[ControlInput | None]) -> None:
        # STWSOSMFTC._after over the stack: z2 += −k2 sign(s) dt, except where the
        # world's anti-windup holds it (a world at a torque limit decides per world)
        st = self.stack
        dz = st._dz
        np.multiply(st.k2, st._sign, out=dz)
        dz *= -st.dt
        hold = self._hold
        hold.fill(False)
        if st.anti_windup:
            np.greater_equal(np.abs(st.tau), st.limit, out=st._push)
            np.logical_or.reduce(st._push, axis=1, out=self._any)
            for w in np.flatnonzero(self._any):
                c = self.controllers[w]
                if inputs[w] is None:
                    continue
                np.dot(c._M, c._dz, out=c._dtau)
                c._dtau *= c.tau
                hold[w] = bool((c._dtau[c._push] > 0).any())
        for w, u in enumerate(inputs):
            if u is None:
                hold[w] = True
        np.add(st.z2, dz, out=st.z2, where=~hold[:, None])


def stacked_controllers(controllers: Sequence[object]) -> StackedSliding | StackedPD:
    """The stack of one controller per world (:func:`stackable_controllers`)."""
    if type(controllers[0]) is PDController:
        return StackedPD(controllers)  # type: ignore[arg-type]
    return StackedSliding(controllers)  # type: ignore[arg-type]


class StackedPD:
    """W worlds' PD controllers (eq. 3.36) in one pass; the gravity term G(q) of each
    world's own nominal model stays per world.

    Args:
        controllers: One reset :class:`PDController` per world.
    """

    def __init__(self, controllers: Sequence[PDController]) -> None:
        self.controllers = list(controllers)
        W, n = len(self.controllers), self.controllers[0].kp.shape[0]
        self.tau, self.error = np.zeros((W, n)), np.zeros((W, n))
        for w, c in enumerate(self.controllers):
            c.bind(self.tau[w], self.error[w])
        self.kp = np.stack([c.kp for c in self.controllers])
        self.kd = np.stack([c.kd for c in self.controllers])
        self.gravity = self.controllers[0].gravity_compensation
        self.q, self.qd = np.zeros((W, n)), np.zeros((W, n))
        self.rq, self.rqd = np.zeros((W, n)), np.zeros((W, n))

    def torque(self, i: int) -> np.ndarray:
        """The i-th world's torque of the last :meth:`compute` [N or N·m]."""
        return self.tau[i]

    def compute(self, inputs: Sequence[ControlInput | None]) -> None:
        """Every active world's torque into its controller's torque array (a view of
        the stack), as ``controller.compute(u)`` gives it."""
        for w, u in enumerate(inputs):
            if u is not None:
                self.q[w], self.qd[w] = u.q, u.qd
                self.rq[w], self.rqd[w] = u.reference.q, u.reference.qd
        tau, e = self.tau, self.error
        np.subtract(self.rq, self.q, out=e)
        np.multiply(self.kp, e, out=tau)
        np.subtract(self.rqd, self.qd, out=e)
        e *= self.kd
        tau += e
        if self.gravity:
            for w, (c, u) in enumerate(zip(self.controllers, inputs, strict=True)):
                if u is not None:
                    tau[w] += c.nominal.bias_forces(self.q[w], c._zero)
