"""The PD and sliding-mode controllers of a batch's worlds as stacks
(anat_mj.loop.stacked)."""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from anat_mj.control.ftc_common import SlidingSurfaceController
from anat_mj.control.pd import PDController
from anat_mj.control.stw_sosm import STWSOSMFTC
from anat_mj.loop.stacked.copies import InputGather
from anat_mj.loop.stacked.dynamics import WorldCalls, native_dynamics
from anat_mj.stages import ControlInput

__all__ = [
    "StackedPD",
    "StackedSliding",
    "controller_stack_key",
    "stackable_controllers",
    "stacked_controllers",
]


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
        self._live = np.zeros(W, bool)
        self._dynamics = self._native_dynamics()
        x = self.inputs
        self._gather = InputGather(
            [x["q"], x["qd"], x["fhat"], x["rq"], x["rqd"], x["rqdd"], self._accommodate],
            self._live,
        )

    def _native_dynamics(self) -> WorldCalls | None:
        """Every world's M(q) and h in one C call (into each nominal model's own buffers,
        as ``nominal.dynamics`` returns them, and h into the stack), where it is built."""
        if native_dynamics() is None:
            return None
        x = self.inputs
        W, n = len(self.controllers), self.stack.n
        self._M_stack = np.zeros((W, n, n))  # every world's M(q), for one matmul
        rows = []
        for w, c in enumerate(self.controllers):
            nominal = c.nominal
            c._M = self._M[w] = self._M_stack[w]  # what the rare branches read
            rows.append((nominal.model, nominal._data, x["q"][w], x["qd"][w],
                         self._M_stack[w].reshape(-1), nominal._h, self._h[w]))  # fmt: skip
        return WorldCalls("dynamics", rows, self._live)

    def torque(self, i: int) -> np.ndarray:
        """The i-th world's torque of the last :meth:`compute` [N or N·m]."""
        return self.controllers[i].tau

    @property
    def torques(self) -> np.ndarray:
        """(W, n) every world's torque of the last :meth:`compute` [N or N·m]."""
        return self.stack.tau

    def compute(self, inputs: Sequence[ControlInput | None]) -> None:
        """Every active world's torque into its controller's ``tau`` (a view of the
        stack), as ``controller.compute(u)`` gives it; None marks a world that ended."""
        st, ctrls, x = self.stack, self.controllers, self.inputs
        q, qd, fhat, rq, rqd, rqdd = (x[k] for k in ("q", "qd", "fhat", "rq", "rqd", "rqdd"))
        for w, u in enumerate(inputs):
            self._live[w] = u is not None
        self._gather.run(inputs)
        np.subtract(q, rq, out=st.e)
        np.subtract(qd, rqd, out=st.edot)
        np.multiply(st.lam, st.e, out=st.s)
        st.s += st.edot
        if self._dynamics is not None:
            self._dynamics()
        else:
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
        if self._dynamics is not None:  # numpy's stacked matmul: each world's dgemv, as np.dot
            np.matmul(self._M_stack, acc[:, :, None], out=st.tau[:, :, None])
        else:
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
        np.logical_not(self._live, out=hold)  # a world that ended keeps its z2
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
        self._live = np.zeros(W, bool)
        fhat, qdd, flags = np.zeros((W, n)), np.zeros((W, n)), np.zeros((W, n), bool)  # unread
        stacks = [self.q, self.qd, fhat, self.rq, self.rqd, qdd, flags]
        self._gather = InputGather(stacks, self._live)

    def torque(self, i: int) -> np.ndarray:
        """The i-th world's torque of the last :meth:`compute` [N or N·m]."""
        return self.tau[i]

    @property
    def torques(self) -> np.ndarray:
        """(W, n) every world's torque of the last :meth:`compute` [N or N·m]."""
        return self.tau

    def compute(self, inputs: Sequence[ControlInput | None]) -> None:
        """Every active world's torque into its controller's torque array (a view of
        the stack), as ``controller.compute(u)`` gives it."""
        for w, u in enumerate(inputs):
            self._live[w] = u is not None
        self._gather.run(inputs)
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
