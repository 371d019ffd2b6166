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
- :class:`StackedMomentum`: the generalized-momentum observers (``momentum``).
- :class:`StackedPD`: the PD controllers.
- :class:`StackedDetectors`: the threshold detectors. The common tick, every residual
  at or below its threshold in a quiet detector, is one comparison over (W, r); a
  world with anything to do runs its own detector's update.

Around the stacks, the batch's per-tick bookkeeping runs as tables bound once and
run in one C call each (``native_dynamics.c``, docs/sweeps.md): the record rows
(:mod:`~anat_mj.loop.stacked.records`), the gathers into the stacks and the feedback
selection (:mod:`~anat_mj.loop.stacked.copies`), the one-sine references
(:mod:`~anat_mj.loop.stacked.references`) and the physics steps
(:mod:`~anat_mj.loop.stacked.physics`).

Whatever is not stacked (other stage types, a plug-in ``module:Class``) runs per
world, as in a single run. Because every world's objects see their own state through
the views, a per-world call (the supervisor's ``remap_sensor``, say) acts on the stack.
"""

from anat_mj.loop.stacked.banks import StackedBank, stackable_banks
from anat_mj.loop.stacked.controllers import (
    StackedPD,
    StackedSliding,
    controller_stack_key,
    stackable_controllers,
    stacked_controllers,
)
from anat_mj.loop.stacked.detectors import StackedDetectors, stackable_detectors
from anat_mj.loop.stacked.momentum import StackedMomentum, stackable_momentum
from anat_mj.observers.bank import BankObserver
from anat_mj.observers.momentum import MomentumObserver


def observer_stack_key(observer: object) -> tuple | None:
    """The key observers must share to be stacked (None: this one never is)."""
    if isinstance(observer, BankObserver) or type(observer) is MomentumObserver:
        return observer.stack_key()  # type: ignore[attr-defined]
    return None


def stacked_observers(observers: list) -> StackedBank | StackedMomentum | None:
    """One stack of the worlds' observers (all of one :func:`observer_stack_key`), or
    None when they cannot be stacked."""
    if stackable_banks(observers):
        return StackedBank(observers)
    if stackable_momentum(observers):
        return StackedMomentum(observers)
    return None


__all__ = [
    "StackedBank",
    "StackedDetectors",
    "StackedMomentum",
    "StackedPD",
    "StackedSliding",
    "controller_stack_key",
    "observer_stack_key",
    "stackable_banks",
    "stackable_controllers",
    "stackable_detectors",
    "stackable_momentum",
    "stacked_controllers",
    "stacked_observers",
]
