"""Per-tick arrays that a lockstep batch can stack over worlds.

A stage that mixes in :class:`StackableState` names its per-tick arrays in
:attr:`~StackableState.state_fields`. A single run holds them as rows of a one-world
stack; a batch (anat_mj.loop.stacked) allocates one (W, size) array per field and
binds each world's stage to its row, so one vectorised call advances every world
while each stage object still reads and writes its own state.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

__all__ = ["StackableState"]


class StackableState:
    """Mixin: per-tick arrays of one size, bound to rows of a stack.

    Subclasses set :attr:`state_fields` and implement :meth:`_state_size`; their
    ``reset`` calls :meth:`_fresh_state`.
    """

    #: Attribute name → dtype of each per-tick array.
    state_fields: ClassVar[dict[str, type]] = {}
    _state: dict[str, np.ndarray] | None = None

    def _state_size(self) -> int:
        """The length of every per-tick array (joints or residuals)."""
        raise NotImplementedError

    def state_arrays(self, worlds: int) -> dict[str, np.ndarray]:
        """Zeroed (worlds, size) arrays, one per :attr:`state_fields`."""
        size = self._state_size()
        return {k: np.zeros((worlds, size), dtype) for k, dtype in self.state_fields.items()}

    def _fresh_state(self) -> None:
        """Zeroed per-tick arrays of one world (at reset)."""
        self._state = None
        self._bind({key: arr[0] for key, arr in self.state_arrays(1).items()})

    def _bind(self, state: dict[str, np.ndarray]) -> None:
        """Hold the per-tick arrays in ``state`` (one world's rows; the current values
        are copied in) and set them as attributes."""
        if self._state is not None:
            for key, arr in state.items():
                np.copyto(arr, self._state[key])
        self._state = state
        for key, arr in state.items():
            setattr(self, key, arr)
        self._bound()

    def _bound(self) -> None:
        """Hook after :meth:`_bind`: rebuild anything that refers to the arrays."""
