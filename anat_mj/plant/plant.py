"""The true system: a private MjModel/MjData stepped with commanded torques, returning
encoder readings after noise and faults, and the ground truth for the recorder.

One control step holds τ_cmd over ``substeps`` physics steps, each split as
``mj_step2`` (actuation at time t: the actuator callbacks, then integration to t + dt)
followed by ``mj_step1`` (positions and sensors at t + dt: the sensor callback). So
the y a step returns is read at the state of the time it reports, with no one-step
sensor lag. Only the recorder and the metrics may read :attr:`Plant.truth`,
:attr:`Plant.model` and :attr:`Plant.data`; the FDI/FTC stack sees y alone.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from types import TracebackType

import mujoco
import numpy as np

from anat_mj.errors import (
    AnatError,
    CallbackOwnershipError,
    ModelParameterError,
    SimulationDivergedError,
)
from anat_mj.faults.actuator import ActuatorChannel, ActuatorFault
from anat_mj.faults.component import ComponentFault
from anat_mj.faults.profiles import Profile
from anat_mj.faults.sensor import SensorFault
from anat_mj.faults.spec import FaultSpec, fault_error
from anat_mj.plant.callbacks import owned_callbacks
from anat_mj.plant.encoders import EncoderConfig, Encoders, encoder_arrays
from anat_mj.plant.layout import ModelLayout, check_faults
from anat_mj.plant.native import NativeWorld, native_hooks

_UNSTABLE = tuple(
    int(getattr(mujoco.mjtWarning, f"mjWARN_BAD{w}")) for w in ("QPOS", "QVEL", "QACC", "CTRL")
)
_POS = int(mujoco.mjtStage.mjSTAGE_POS)
#: Each encoder's MJCF noise and the model's resolution, no bias walk.
DEFAULT_ENCODER = EncoderConfig()


class PlantStateError(AnatError, RuntimeError):
    """step() before reset(), or after a divergence without a new reset()."""


@dataclass
class PlantTruth:
    """Ground truth for the recorder and the metrics ONLY. The arrays are views,
    updated in place every step (copy to keep).

    Attributes:
        t: Time [s] of the last step's end.
        q: (n,) true positions [m or rad].
        qd: (n,) true velocities [m/s or rad/s].
        y: (n,) the encoder readings returned.
        tau_cmd: (n,) commanded torque of the last step [N or N·m].
        tau_act: (n,) joint force the actuators applied over the last physics step,
            after faults and force limits (``qfrc_actuator``) [N or N·m].
        beta: (n_faults,) each fault's profile β(t) ∈ [0, 1] at ``t``.
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    y: np.ndarray
    tau_cmd: np.ndarray
    tau_act: np.ndarray
    beta: np.ndarray = field(default_factory=lambda: np.zeros(0))


class Plant:
    """The ANAT arm as the true, faulty system.

    Args:
        model: An assembled arm (joints ``q1..qn``, actuators and ``jointpos`` sensors
            named like their joint, a ``user`` sensor of stage pos). The plant takes a
            private copy; the caller's model is never changed.
        faults: The faults to inject (several at once, any joints).
        encoder: The encoder model.
        rng: The run's generator; split with ``spawn`` into noise, bias walk and one
            stream per fault. None: fresh OS entropy (not reproducible).
        substeps: Physics steps per :meth:`step` (the control period is
            ``substeps·timestep``).

    Raises:
        FaultDefinitionError: A fault that does not fit the model (message
            ``fault '<id>' field '<field>': ...``, attributes ``fault_id``, ``field``).
        ModelParameterError: A model without the contract names, bad encoder settings.

    Use it as a context manager: ``with Plant(m, faults) as plant: y = plant.reset(q0)``.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        faults: Sequence[FaultSpec] = (),
        encoder: EncoderConfig = DEFAULT_ENCODER,
        rng: np.random.Generator | None = None,
        substeps: int = 1,
    ) -> None:
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ModelParameterError(f"Plant.substeps: expected an integer >= 1, got {substeps!r}")
        self._m = m = copy.deepcopy(model)
        self._d = d = mujoco.MjData(m)
        self._layout = layout = ModelLayout.of(m)
        self._dt = float(m.opt.timestep)
        self._substeps = substeps
        self._specs = tuple(faults)
        self._ids = check_faults(self._specs, layout)
        rng = rng if rng is not None else np.random.default_rng()
        streams = rng.spawn(2 + len(self._specs))
        noise, res, walk = encoder_arrays(encoder, m, layout)
        self._enc = Encoders(self._dt, noise, res, walk, streams[0], streams[1])
        self._build_faults(streams[2:])
        n = layout.n
        a0 = layout.sensor_adr0
        self._y = d.sensordata[a0 : a0 + n]
        self._ctrl_all = d.ctrl  # MjData's attributes build a new view on every access
        self._ctrl = d.ctrl[layout.actuator_of_joint[0] : layout.actuator_of_joint[0] + n]
        self._warn = d.warning.number
        self._tau_cmd = np.zeros(n)
        self.truth = PlantTruth(0.0, d.qpos, d.qvel, self._y, self._tau_cmd, d.qfrc_actuator)
        self.truth.beta = np.zeros(len(self._specs))
        # RK4 calls the actuator hooks at four stage times: only the Python ones follow.
        rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        self._native = (
            None
            if native_hooks() is None or rk4
            else NativeWorld(m, d, a0, self._enc, self._sensor_faults, self._channels)
        )
        self._native_live = False
        self._stack: ExitStack | None = None
        self._ready = False
        #: joint index → its (range, limited, solref) before the brake engaged
        self._braked: dict[int, tuple[np.ndarray, int, np.ndarray]] = {}

    def _build_faults(self, streams: Sequence[np.random.Generator]) -> None:
        m, d, layout = self._m, self._d, self._layout
        self._sensor_faults: list[SensorFault] = []
        self._components: list[ComponentFault] = []
        per_actuator: dict[int, list[ActuatorFault]] = {}
        self._profiles: list[Profile] = []
        #: (t, until): truth.beta was evaluated at t and holds still before until [s]
        self._betas_steady = (math.inf, -math.inf)
        for spec, rng in zip(self._specs, streams, strict=True):
            j = layout.joint_index.get(spec.joint, -1) if spec.joint is not None else -1
            if spec.target == "sensor":
                lo, hi = layout.q_range[j]
                f = SensorFault(spec, j, self._dt, (float(lo), float(hi)), rng)
                self._sensor_faults.append(f)
            elif spec.target == "actuator":
                f = ActuatorFault(spec, rng)
                per_actuator.setdefault(int(layout.actuator_of_joint[j]), []).append(f)
            else:
                f = ComponentFault(spec, m, d, j, rng)
                self._components.append(f)
            self._profiles.append(f.profile)
        self._channels: dict[int, ActuatorChannel] = {}
        for act, fs in per_actuator.items():
            ch = ActuatorChannel(fs, float(m.actuator_gainprm[act, 0]), layout.force_limit[act])
            for f in fs:
                if f.kind == "saturation" and not f.m <= ch.limit:
                    fid = self._ids[self._profiles.index(f.profile)]
                    raise fault_error(
                        fid, "magnitude", f"expected <= the actuator's limit {ch.limit}, got {f.m}"
                    )
            if ch.needs_gain:
                m.actuator_gaintype[act] = mujoco.mjtGain.mjGAIN_USER
            if ch.needs_bias:
                m.actuator_biastype[act] = mujoco.mjtBias.mjBIAS_USER
            self._channels[act] = ch

    @property
    def native_capable(self) -> bool:
        """Whether this plant can run MuJoCo's callbacks in C (:mod:`anat_mj.plant.native`)."""
        return self._native is not None

    # -- callbacks ---------------------------------------------------------------------
    def _on_sensor(self, d: mujoco.MjData, stage: int) -> None:
        if stage != _POS or d is not self._d:
            return  # another MjData of this model (a scratch copy): no encoder model
        t = d.time
        k = round(t / self._dt)
        y = self._y
        self._enc.apply(k, y)
        for f in self._sensor_faults:
            f.apply(t, k, y)

    def _on_gain(self, d: mujoco.MjData, i: int) -> float:
        ctrl = self._ctrl_all if d is self._d else d.ctrl  # a scratch MjData: its own
        return self._channels[i].gain(d.time, float(ctrl[i]))

    def _on_bias(self, d: mujoco.MjData, i: int) -> float:
        ctrl = self._ctrl_all if d is self._d else d.ctrl
        return self._channels[i].bias(d.time, float(ctrl[i]))

    # -- context -----------------------------------------------------------------------
    def __enter__(self) -> Plant:
        if self._stack is not None:
            raise CallbackOwnershipError(f"{self._name()}: already entered")
        stack = ExitStack()
        self._native_live = stack.enter_context(
            owned_callbacks(
                self._name(), self._m, self._on_sensor, self._on_gain, self._on_bias, self._native
            )
        )
        self._stack = stack
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        stack, self._stack, self._ready = self._stack, None, False
        if stack is not None:
            stack.close()

    def _name(self) -> str:
        return f"Plant({self._layout.name} @ {id(self):#x})"

    # -- stepping ----------------------------------------------------------------------
    def reset(self, q0: np.ndarray, qd0: np.ndarray | None = None) -> np.ndarray:
        """Start a run at q0 [m or rad], qd0 [m/s or rad/s] (zero when None), t = 0.

        Returns:
            y(0): (n,) encoder readings at t = 0.
        """
        if self._stack is None:
            raise CallbackOwnershipError(
                f"{self._name()}: reset() outside the with-block; use `with Plant(...) as p:`"
            )
        m, d, n = self._m, self._d, self._layout.n
        q0 = _state_vector("q0", q0, n)
        qd0 = np.zeros(n) if qd0 is None else _state_vector("qd0", qd0, n)
        for c in self._components:
            c.restore()
        self._release_brakes()
        mujoco.mj_resetData(m, d)  # also zeroes qacc_warmstart: runs replay bit for bit
        d.qpos[:] = q0
        d.qvel[:] = qd0
        self._enc.reset()
        for p in self._profiles:
            p.rearm()  # a trigger of the last run had moved its window
        self._betas_steady = (math.inf, -math.inf)  # truth.beta evaluated afresh
        for f in self._sensor_faults:
            f.reset()
        for ch in self._channels.values():
            ch.reset()
        self._tau_cmd[:] = 0.0
        if self._native_live:
            self._native.reset()  # type: ignore[union-attr]
            self._native.prepare_sensors(d.time, round(d.time / self._dt))  # type: ignore[union-attr]
        mujoco.mj_step1(m, d)
        self._check()
        self._ready = True
        self._update_truth()
        return self._y.copy()

    def step(self, tau_cmd: np.ndarray) -> np.ndarray:
        """Apply τ_cmd [N or N·m] for ``substeps`` physics steps.

        Returns:
            y: (n,) encoder readings at the new time (a copy).

        Raises:
            SimulationDivergedError: Non-finite state or a MuJoCo instability warning
                (``.time`` is the time reached).
        """
        if not self._ready:
            self._not_ready()
        m, d = self._m, self._d
        self._tau_cmd[:] = tau_cmd
        self._ctrl[:] = self._tau_cmd
        for _ in range(self._substeps):
            self.prepare_step(d.time)
            mujoco.mj_step2(m, d)
            mujoco.mj_step1(m, d)
            self._check()
        self._update_truth()
        return self._y.copy()

    # -- stepping with other plants (anat_mj.plant.stack) ------------------------------
    @property
    def steps_in_batch(self) -> bool:
        """Whether a :class:`~anat_mj.plant.stack.PlantStack` may run this plant's
        physics step in C with other worlds': one physics step per control period, and
        MuJoCo's hooks in C."""
        return self._substeps == 1 and self._native_live and self._ready

    @property
    def command_address(self) -> int:
        """Index in ``ctrl`` of q1's actuator (the actuators are consecutive)."""
        return int(self._layout.actuator_of_joint[0])

    @property
    def encoder_address(self) -> int:
        """Index in ``sensordata`` of q1's encoder (the encoders are consecutive)."""
        return int(self._layout.sensor_adr0)

    def share_command(self, row: np.ndarray) -> None:
        """Hold the commanded torque (``truth.tau_cmd``) in ``row``, a (n,) row of a
        batch's torque stack that the batch writes before each step."""
        row[...] = self._tau_cmd
        self._tau_cmd = self.truth.tau_cmd = row

    def prepare_step(self, t: float) -> None:
        """Everything one physics step at time t [s] needs before MuJoCo runs it, once
        the command is in ``ctrl`` (the first half of :meth:`step`'s loop body): the
        component faults, and what the C hooks read at the step's two times (the
        faulted actuators' gain and bias at t, the sensors at t + dt)."""
        for c in self._components:
            c.update(t)
        if self._native_live:
            self._native.prepare_actuators(t)  # type: ignore[union-attr]
            t1 = t + self._dt
            self._native.prepare_sensors(t1, round(t1 / self._dt))  # type: ignore[union-attr]

    def finish_step(self, t: float, unstable: bool) -> None:
        """After MuJoCo stepped to time t [s]: raise as :meth:`step` does where it
        raised an instability warning, else update the truth.

        Raises:
            SimulationDivergedError: As :meth:`step`.
        """
        if unstable:
            self._check()
        self._update_truth(t)

    def brake(self, joint: int) -> float:
        """Engage the holding brake of ``joint`` (0-based) at its present position, on the
        supervisor's command (through the runner, the plant's only holder).

        The brake is modelled like the ``locked`` fault (docs/faults.md): the joint's
        limits collapse onto its position, with a stiff ``solref`` of two timesteps, so
        MuJoCo's constraint solver holds it and the rest of the arm feels the reaction.
        It is an ideal holding brake: no holding-torque limit, engaged within the
        step. Released by :meth:`reset`.

        Returns:
            The position it holds [m or rad] (truth side: the runner logs it).
        """
        m, j = self._m, int(joint)
        q = float(self._d.qpos[m.jnt_qposadr[j]])
        if j not in self._braked:
            self._braked[j] = (m.jnt_range[j].copy(), int(m.jnt_limited[j]), m.jnt_solref[j].copy())
        m.jnt_range[j] = (q, q)
        m.jnt_limited[j] = 1
        m.jnt_solref[j] = (2.0 * m.opt.timestep, 1.0)
        return q

    def set_fault_window(
        self, index: int, onset: float | None = None, end: float | None = None
    ) -> None:
        """Move fault ``index``'s onset or end [s] (a trigger fired; the loop's
        :mod:`anat_mj.loop.triggers` calls it before the physics step that may use it).

        Every cache of what the profiles hold still over is dropped, so the next step
        evaluates the faults afresh (a run without triggers never calls this).
        """
        profile = self._profiles[index]
        if onset is not None:
            profile.onset = onset
        if end is not None:
            profile.end = end
        self._betas_steady = (math.inf, -math.inf)
        if self._native is not None:
            self._native.forget_steady()

    @property
    def braked(self) -> tuple[int, ...]:
        """The joints whose brake is engaged (0-based)."""
        return tuple(sorted(self._braked))

    def _release_brakes(self) -> None:
        m = self._m
        for j, limits in self._braked.items():
            m.jnt_range[j], m.jnt_limited[j], m.jnt_solref[j] = limits
        self._braked = {}

    def _not_ready(self) -> None:
        if self._stack is None:
            raise CallbackOwnershipError(
                f"{self._name()}: step() outside the with-block; use `with Plant(...) as p:`"
            )
        raise PlantStateError(
            f"{self._name()}: call reset(q0) first (after construction or a divergence)"
        )

    def _check(self) -> None:
        w = self._warn
        if w[_UNSTABLE[0]] or w[_UNSTABLE[1]] or w[_UNSTABLE[2]] or w[_UNSTABLE[3]]:
            self._ready = False
            err = SimulationDivergedError(
                f"Plant({self._layout.name}): the simulation diverged at t = {self._d.time:.6f} s "
                f"(MuJoCo warnings BADQPOS/BADQVEL/BADQACC/BADCTRL = "
                f"{[int(w[i]) for i in _UNSTABLE]})"
            )
            err.time = float(self._d.time)  # type: ignore[attr-defined]
            raise err

    def _update_truth(self, t: float | None = None) -> None:
        truth = self.truth
        truth.t = t = self._d.time if t is None else t
        since, until = self._betas_steady
        if since <= t < until:  # no profile can have moved since the last evaluation
            return
        beta = truth.beta
        for i, p in enumerate(self._profiles):
            beta[i] = p.beta(t)
        self._betas_steady = (t, min((p.steady_until(t) for p in self._profiles), default=math.inf))

    # -- read-only facts ---------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulation time [s]."""
        return float(self._d.time)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self._layout.n

    @property
    def joint_names(self) -> tuple[str, ...]:
        """``("q1", ..., "qn")``."""
        return self._layout.joint_names

    @property
    def fault_ids(self) -> tuple[str, ...]:
        """The faults' resolved ids, in definition order (the order of ``truth.beta``)."""
        return self._ids

    @property
    def dt(self) -> float:
        """Control period [s]: ``substeps`` physics timesteps."""
        return self._dt * self._substeps

    @property
    def model(self) -> mujoco.MjModel:
        """The private, true (faulty) model. Truth side only."""
        return self._m

    @property
    def data(self) -> mujoco.MjData:
        """The true MjData. Truth side only."""
        return self._d


def _state_vector(name: str, value: np.ndarray, n: int) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,) or not np.isfinite(arr).all():
        raise ModelParameterError(f"Plant.reset {name}: expected {n} finite values, got {value!r}")
    return arr


__all__ = ["DEFAULT_ENCODER", "Plant", "PlantStateError", "PlantTruth"]
