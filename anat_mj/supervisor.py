"""The supervisor: acts on the detector's isolation decisions.

- An isolated **sensor** fault on joint j: from that tick on, the controller's
  position feedback for j is the observer's estimate instead of the encoder
  (the reconfiguration the thesis names as its contribution, §4.2).
- An isolated **actuator** fault on joint j: the controller is told to accommodate
  it with the observer's fault estimate (``ControlInput.accommodate``, §4.4).

Both actions are returned as events with their times.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from anat_mj.stages import Decision


class Supervisor:
    """Latches isolation decisions into a reconfiguration state.

    Args:
        joint_names: ``q1..qn``.
        reconfigure: Act on decisions; when False the decisions are only logged
            (the passive case of table 2.1).
    """

    def __init__(self, joint_names: tuple[str, ...], reconfigure: bool = True) -> None:
        self.joint_names = joint_names
        self.reconfigure = reconfigure
        self.index = {name: i for i, name in enumerate(joint_names)}
        n = len(joint_names)
        self.sensor_ok = np.ones(n, bool)
        self.accommodate = np.zeros(n, bool)
        self.events: list[dict[str, Any]] = []
        self._seen: set[tuple[str, str]] = set()

    def update(self, t: float, decision: Decision | None) -> None:
        """Take one tick's decision."""
        if decision is not None and decision.isolated is not None:
            key = decision.isolated
            if key not in self._seen:
                self._seen.add(key)
                self._act(t, key, decision.magnitude)

    def _act(self, t: float, key: tuple[str, str], magnitude: float | None) -> None:
        target, joint = key
        event: dict[str, Any] = {
            "time": t,
            "target": target,
            "joint": joint,
            "magnitude": magnitude,
            "action": "none",
        }
        if self.reconfigure and joint in self.index:
            if target == "sensor":
                self.sensor_ok[self.index[joint]] = False
                event["action"] = "position feedback switched to the observer's estimate"
            elif target == "actuator":
                self.accommodate[self.index[joint]] = True
                event["action"] = "fault estimate accommodated by the controller"
        self.events.append(event)
