"""The stage contract: the typed interfaces of the closed loop's stages, over a world axis.

One control tick runs, in this order (DESIGN.md):
plant → observer → detector → supervisor → controller.

Every stage steps W worlds at once: its inputs and outputs carry a leading world
axis, ``(W, n)`` for joint vectors, ``(W, r)`` for residuals. A single run is W = 1
through the same code, as a lockstep batch of W scenarios is W (anat_mj.loop). Each
world has its own nominal model (its own mismatch draw), gathered in a
:class:`~anat_mj.model.nominal.NominalStack`.

Every stage sees only what a real controller sees: the measured positions ``y``,
the torque it commanded, the reference and the nominal models. None of these
interfaces carries the plant, its MjData or its true state, which is what makes
information separation structural: a stage has nothing to reach through.

Arrays are NumPy float64 (bool where said). ``n`` is the number of joints, ``r`` the
number of residuals. Stages preallocate in ``reset`` and may return views of their
own arrays from ``update``; the loop copies what it records. Per-world events that
are rare by nature (an isolation, the compensation switched on for one joint) are
handled by the stage for the worlds that flag them.

For use outside the loop (tests, notebooks), ``reset`` also takes one
:class:`~anat_mj.model.nominal.NominalModel`: the stage then runs W = 1 and takes and
returns ``(n,)`` arrays (:func:`world_axis`).

A user's own stage is any class deriving from one of these bases, named in a
scenario as ``module:Class`` (docs/extending.md, docs/stages.md).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from anat_mj.errors import ScenarioError
from anat_mj.model.nominal import NominalModel, NominalStack

__all__ = [
    "ControlInput",
    "Controller",
    "Decision",
    "Detector",
    "Observer",
    "ObserverOutput",
    "OneWorld",
    "ReferenceSample",
    "ResidualSpec",
    "lift_input",
    "world_axis",
]

#: What a bank's signature isolates: a faulty encoder or a faulty actuator.
Target = Literal["sensor", "actuator"]
#: How a controller receives an isolated actuator fault's estimate (Controller).
FaultCompensation = Literal["loop", "always", "isolated", "passive"]
TARGETS: tuple[Target, ...] = ("sensor", "actuator")


@dataclass
class ObserverOutput:
    """What an observer gives the rest of the loop after one update.

    Attributes:
        qhat: (W, n) position estimate [m or rad].
        qdhat: (W, n) velocity estimate [m/s or rad/s].
        fhat: (W, n) estimated unknown input / actuator fault [N or N·m]; zeros if the
            observer does not reconstruct one.
        residuals: (W, r) non-negative residual values, ordered as the names of the
            :class:`ResidualSpec` that ``reset`` returned.
    """

    qhat: np.ndarray
    qdhat: np.ndarray
    fhat: np.ndarray
    residuals: np.ndarray


@dataclass(frozen=True)
class ResidualSpec:
    """What an observer's residuals are, as :meth:`Observer.reset` returns it.

    Attributes:
        names: (r,) residual names, unique, e.g. ``("hgo.dos.q1", ...)``; the order of
            :attr:`ObserverOutput.residuals`.
        signature: (r, n) bool fault signature table: ``signature[k, j]`` is True when a
            fault on joint j (its sensor or its actuator, see ``isolates``) fires
            residual k. Stored as a read-only copy.
        isolates: What a fired signature column isolates.

    Raises:
        ScenarioError: A signature that is not (r, n) bool-like, duplicate names, or an
            unknown target; the message shows what was received.
    """

    names: tuple[str, ...]
    signature: np.ndarray = field(repr=False)
    isolates: Target

    def __post_init__(self) -> None:
        names = tuple(self.names)
        if len(set(names)) != len(names) or not all(isinstance(n, str) for n in names):
            raise ScenarioError(f"ResidualSpec.names: expected unique strings, got {names!r}")
        sig = np.array(self.signature, dtype=bool, copy=True)
        if sig.ndim != 2 or sig.shape[0] != len(names):
            raise ScenarioError(
                f"ResidualSpec.signature: expected shape ({len(names)}, n), one row per "
                f"residual, got {sig.shape}"
            )
        if self.isolates not in TARGETS:
            raise ScenarioError(
                f"ResidualSpec.isolates: expected one of {list(TARGETS)}, got {self.isolates!r}"
            )
        sig.flags.writeable = False
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "signature", sig)

    @property
    def size(self) -> int:
        """r, the number of residuals."""
        return len(self.names)


class Observer(ABC):
    """Estimates state and unknown inputs from measured positions and commanded torques.

    Subclasses take their tuning as keyword arguments in ``__init__`` (validated
    there); :meth:`reset` returns what their residuals are (:class:`ResidualSpec`).
    """

    @abstractmethod
    def reset(self, nominal: NominalStack, y0: np.ndarray, tau0: np.ndarray) -> ResidualSpec:
        """Prepare for a run of W worlds: preallocate, set the initial estimates from
        ``y0`` (W, n), and return the residuals' names, signature table and target (one
        spec for every world)."""

    @abstractmethod
    def update(self, t: float, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        """Advance one control period.

        Args:
            t: Time of the measurement [s] (every world's: they step in lockstep).
            y: (W, n) measured positions at ``t`` [m or rad].
            tau: (W, n) torque commanded over the period ending at ``t`` [N or N·m].
        """

    def remap_sensor(
        self, world: int, joint: int, scale: float, shift: float, velocity: float | None = None
    ) -> bool:
        """Move the state that tracks sensor ``joint`` of ``world`` into new reading
        coordinates.

        The supervisor calls this when it starts (or changes) correcting a faulty
        reading: from the next update the observer sees ``y' = scale·y + shift`` on
        that joint of that world, and its estimates of that joint's position and velocity should
        follow (``x1 ← scale·x1 + shift``, ``x2 ← scale·x2``), so that the correction
        is no new jump in its innovation.

        Args:
            world: Index of the world.
            joint: Index of the joint.
            scale: Factor on the reading [-].
            shift: Offset added after scaling [m or rad].
            velocity: The joint's velocity in the new coordinates [m/s or rad/s],
                when the caller knows it better than the observer (right after a
                reading's jump, whose transient the observer's velocity still
                carries); None keeps the scaled velocity.

        Returns:
            Whether the observer moved its state. The default does nothing and returns
            False: the observer then sees the correction as a jump (a transient).
        """
        return False


@dataclass(slots=True)
class Decision:
    """A detector's output for one world after one update.

    Attributes:
        alarms: (r,) bool (the world's row of the detector's alarms): residual k is
            above its threshold (after persistence).
        isolated: ``(target, joint)``, e.g. ``("sensor", "q3")``: the latest isolation
            (the fired residuals matched a column of the signature table); else None.
        magnitude: Estimated fault magnitude for the isolated joint, or None.
        new_isolation: True on the one tick at which ``isolated`` was decided (an
            alarm episode isolates once; a later episode may isolate again).
    """

    alarms: np.ndarray
    isolated: tuple[Target, str] | None = None
    magnitude: float | None = None
    new_isolation: bool = False


class Detector(ABC):
    """Turns residuals into alarms and an isolation decision."""

    #: (W, r) thresholds in force, recorded as ``threshold.<residual>``.
    thresholds: np.ndarray

    @abstractmethod
    def reset(self, nominal: NominalStack, residuals: ResidualSpec) -> None:
        """Prepare for a run of W worlds, from the residuals its observer's reset
        returned."""

    @abstractmethod
    def update(self, t: float, output: ObserverOutput) -> Sequence[Decision]:
        """Evaluate one tick's residuals (W, r): one decision per world."""


@dataclass
class ReferenceSample:
    """The reference at one instant: (W, n) position [m or rad], velocity [m/s or
    rad/s] and acceleration [m/s² or rad/s²]."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


@dataclass
class ControlInput:
    """Everything a controller may use at one tick.

    Attributes:
        t: Time [s].
        q: (W, n) position feedback: the measurement, or, for a joint whose sensor the
            supervisor has isolated as faulty, the observer's estimate.
        qd: (W, n) velocity estimate (the observer's x̂2, or a filtered difference of y).
        fhat: (W, n) the observer's estimate of the unknown input (faults and model
            uncertainty) in joint-force units [N or N·m]; zeros without an observer.
        reference: The reference sample at ``t``.
        sensor_ok: (W, n) bool, False where the supervisor reconfigured a sensor.
        accommodate: (W, n) bool, True where the supervisor isolated an actuator fault
            that the controller should accommodate with ``fhat``.
    """

    t: float
    q: np.ndarray
    qd: np.ndarray
    fhat: np.ndarray
    reference: ReferenceSample
    sensor_ok: np.ndarray
    accommodate: np.ndarray


class Controller(ABC):
    """Computes the commanded torque. Output is clipped to the torque limits by the
    runner; a controller with integral action should apply its own anti-windup."""

    #: How an isolated actuator fault's estimate reaches the command: ``"loop"`` (the
    #: controller ignores ``fhat``; the loop subtracts f̂_j on joints marked for
    #: accommodation), ``"always"`` or ``"isolated"`` (the controller compensates
    #: ``fhat`` itself, on every joint or on marked ones), ``"passive"`` (no FDI
    #: information is used: nothing is compensated).
    fault_compensation: FaultCompensation = "loop"
    #: The observer type of the FDI bank whose ``fhat`` this controller receives;
    #: None: the first bank that isolates actuator faults, else the first bank.
    fhat_source: str | None = None

    @abstractmethod
    def reset(self, nominal: NominalStack) -> None:
        """Prepare for a run of W worlds."""

    @abstractmethod
    def compute(self, u: ControlInput) -> np.ndarray:
        """(W, n) commanded torque [N or N·m]."""


def world_axis(nominal: NominalModel | NominalStack) -> tuple[NominalStack, bool]:
    """The worlds a stage's ``reset`` received, and whether it was one bare
    :class:`~anat_mj.model.nominal.NominalModel` (then the stage runs W = 1 and takes
    and returns ``(n,)`` arrays: its own use outside the loop).

    Raises:
        ScenarioError: Neither a NominalModel nor a NominalStack.
    """
    if isinstance(nominal, NominalStack):
        return nominal, False
    if isinstance(nominal, NominalModel):
        return NominalStack([nominal]), True
    raise ScenarioError(
        f"reset: expected a NominalStack (or one NominalModel), got {type(nominal).__name__}"
    )


class OneWorld:
    """An observer's own use outside the loop (:func:`world_axis`): the (n,) inputs
    copied into stable (1, n) rows, and the world-axis output seen as (n,) views.

    Args:
        output: The observer's (1, ·) output, updated in place by its updates.
    """

    def __init__(self, output: ObserverOutput) -> None:
        self.inputs = np.zeros((2, *output.qhat.shape))
        self.output = ObserverOutput(*(a[0] for a in (output.qhat, output.qdhat, output.fhat,
                                                      output.residuals)))  # fmt: skip

    def rows(self, y: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(y, τ) (n,) as the (1, n) rows the observer's world-axis update takes."""
        self.inputs[0, 0], self.inputs[1, 0] = y, tau
        return self.inputs[0], self.inputs[1]


def lift_input(u: ControlInput) -> ControlInput:
    """``u`` with (n,) arrays as a one-world input with (1, n) views (a stage's own use
    outside the loop, :func:`world_axis`)."""
    r = u.reference
    return ControlInput(
        t=u.t,
        q=u.q[None],
        qd=u.qd[None],
        fhat=u.fhat[None],
        reference=ReferenceSample(r.q[None], r.qd[None], r.qdd[None]),
        sensor_ok=u.sensor_ok[None],
        accommodate=u.accommodate[None],
    )
