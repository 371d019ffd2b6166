"""The one owner of MuJoCo's process-global ``mjcb_sensor`` / ``mjcb_act_gain`` /
``mjcb_act_bias`` hooks.

Design (kept thin so an engine plugin can replace it):

- One live owner per process. :func:`owned_callbacks` installs three dispatchers for
  one model and refuses a second live plant with :class:`CallbackOwnershipError`;
  plants used one after the other are fine.
- A batch of plants stepped in lockstep (``anat_mj.loop.batch``) makes the batch the
  one owner: inside :func:`batch_callbacks`, each plant's :func:`owned_callbacks`
  registers its handlers for its own model (every plant holds a private copy), and
  the batch's dispatchers hand each call to the plant whose model it is.
- Dispatch by model identity: MuJoCo passes the same Python ``MjModel`` object the
  plant stepped, so a call for any other model (the controller's nominal model runs
  ``mj_forward``, and it has the ``fault_hook`` user sensor too) is handed to whatever
  callback was installed before, or ignored (sensor) / answered 0 (gain, bias).
- The previous callbacks are restored on exit, also when the block raises.
- The C hooks (:mod:`anat_mj.plant.native`) replace the Python dispatchers where a
  plant brings a :class:`~anat_mj.plant.native.NativeWorld`, the library is built and
  no callback was installed before (a C hook cannot hand a call on to a Python one).
  They dispatch by model pointer in the same way. ``owned_callbacks`` yields whether
  they serve the plant, which must then prepare each physics step.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import mujoco

from anat_mj.errors import CallbackOwnershipError
from anat_mj.plant.native import NativeWorld, native_hooks

__all__ = ["batch_callbacks", "installed", "live_owner", "owned_callbacks"]

SensorHandler = Callable[[mujoco.MjData, int], None]
ActHandler = Callable[[mujoco.MjData, int], float]

_live: dict[str, Any] = {"owner": None, "batch": None, "native": None}


def live_owner() -> str | None:
    """A description of the live owner, or None when the callbacks are free."""
    return _live["owner"]


def installed() -> dict[str, Any]:
    """The three callbacks MuJoCo holds right now (None where unset)."""
    return {
        "sensor": mujoco.get_mjcb_sensor(),
        "act_gain": mujoco.get_mjcb_act_gain(),
        "act_bias": mujoco.get_mjcb_act_bias(),
    }


@contextmanager
def _owning(
    owner: str, dispatchers: Callable[[Any, Any, Any], tuple[Any, Any, Any]]
) -> Iterator[None]:
    """Install ``dispatchers(prev_sensor, prev_gain, prev_bias)`` (the three hooks, each
    handed what was installed before, for the models it does not serve) while the block
    runs, as the one live owner; restore the previous hooks on exit."""
    if _live["owner"] is not None:
        raise CallbackOwnershipError(
            f"{owner}: MuJoCo's callbacks are process-global and already owned by "
            f"{_live['owner']}; leave that plant's with-block before entering another "
            "(or run plants in separate processes)"
        )
    prev = tuple(installed().values())  # (sensor, act_gain, act_bias)
    hooks = dispatchers(*prev)
    setters = (mujoco.set_mjcb_sensor, mujoco.set_mjcb_act_gain, mujoco.set_mjcb_act_bias)
    _live["owner"] = owner
    try:
        for set_hook, hook in zip(setters, hooks, strict=True):
            set_hook(hook)
        yield
    finally:
        for set_hook, hook in zip(setters, prev, strict=True):
            set_hook(hook)
        _live["owner"] = None


def _python_dispatchers(
    handlers: dict[int, tuple[SensorHandler, ActHandler, ActHandler]],
) -> Callable[[Any, Any, Any], tuple[Any, Any, Any]]:
    """The Python dispatchers for :func:`_owning`: each call goes to the handlers of the
    model MuJoCo passes (found by its identity), else to what was installed before,
    else is ignored (sensor) or answered 0 (gain, bias)."""

    def dispatchers(prev_sensor: Any, prev_gain: Any, prev_bias: Any) -> tuple[Any, Any, Any]:
        def _sensor(m: mujoco.MjModel, d: mujoco.MjData, stage: int) -> None:
            entry = handlers.get(id(m))
            if entry is not None:
                entry[0](d, stage)
            elif prev_sensor is not None:
                prev_sensor(m, d, stage)

        def actuator(slot: int, prev: Any) -> Callable[[mujoco.MjModel, mujoco.MjData, int], float]:
            def _act(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
                entry = handlers.get(id(m))
                if entry is not None:
                    return entry[slot](d, i)
                return prev(m, d, i) if prev is not None else 0.0

            return _act

        return _sensor, actuator(1, prev_gain), actuator(2, prev_bias)

    return dispatchers


@contextmanager
def owned_callbacks(
    owner: str,
    model: mujoco.MjModel,
    sensor: SensorHandler,
    act_gain: ActHandler,
    act_bias: ActHandler,
    native: NativeWorld | None = None,
) -> Iterator[bool]:
    """Install the dispatchers for ``model`` while the block runs (inside
    :func:`batch_callbacks`: register them with the batch).

    Args:
        owner: Who owns them, for the refusal message (``Plant(anat_t4_nowrist)``).
        model: The only model the handlers are called for.
        sensor: ``sensor(d, stage)``, edits ``d.sensordata`` in place.
        act_gain: ``act_gain(d, actuator_id)`` -> gain.
        act_bias: ``act_bias(d, actuator_id)`` -> bias [N or N·m].
        native: The plant's registration with the C hooks; None: Python only.

    Yields:
        Whether the C hooks serve the plant (it must then prepare every physics step).

    Raises:
        CallbackOwnershipError: Another owner is live; a plant without a native
            registration inside a batch that runs the C hooks.
    """
    batch = _live["batch"]
    if batch is not None:
        key = id(model)  # the plant keeps its model alive while it is registered
        if key in batch:
            raise CallbackOwnershipError(f"{owner}: its model is registered in the batch already")
        hooks = _live["native"]
        if hooks is not None and native is None:
            raise CallbackOwnershipError(f"{owner}: the batch runs the C hooks; this plant cannot")
        batch[key] = (sensor, act_gain, act_bias)
        if hooks is not None:
            native.register(hooks)  # type: ignore[union-attr]
        try:
            yield hooks is not None
        finally:
            del batch[key]
            if hooks is not None:
                native.unregister(hooks)  # type: ignore[union-attr]
        return
    hooks = native_hooks() if native is not None else None
    if hooks is not None and not any(installed().values()):
        with _owning(owner, lambda *_: (hooks.sensor, hooks.gain, hooks.bias)):
            native.register(hooks)  # type: ignore[union-attr]
            try:
                yield True
            finally:
                native.unregister(hooks)  # type: ignore[union-attr]
        return

    with _owning(owner, _python_dispatchers({id(model): (sensor, act_gain, act_bias)})):
        yield False


@contextmanager
def batch_callbacks(owner: str, native: bool = False) -> Iterator[None]:
    """Own the callbacks for a batch of plants while the block runs.

    Inside the block, each plant's :func:`owned_callbacks` registers its handlers for
    its own model instead of refusing; the dispatchers find the handlers by the model
    MuJoCo passes (its identity), so a fault of one world never acts in another. A
    call for an unregistered model (a controller's nominal model) goes to whatever
    was installed before, as with one plant.

    Args:
        owner: Who owns them, for the refusal message (``run_batch(4 worlds)``).
        native: Run the C hooks (every plant entered must bring a native
            registration) where they are built and no callback was installed before.

    Raises:
        CallbackOwnershipError: Another owner is live, or a plant entered in the block
            is still registered when it ends.
    """
    handlers: dict[int, tuple[SensorHandler, ActHandler, ActHandler]] = {}
    hooks = native_hooks() if native and not any(installed().values()) else None
    # Python: by the model's identity; the C hooks: by the model pointer
    with _owning(
        owner,
        _python_dispatchers(handlers)
        if hooks is None
        else lambda *_: (hooks.sensor, hooks.gain, hooks.bias),
    ):
        _live["batch"], _live["native"] = handlers, hooks
        try:
            yield
        finally:
            _live["batch"], _live["native"] = None, None
        if handlers:  # a plant entered in the block outlives it: it would lose its faults
            raise CallbackOwnershipError(
                f"{owner}: {len(handlers)} plant(s) still registered when the batch ended; "
                "leave every plant's with-block inside the batch's"
            )
