"""Preallocated per-tick columns of a run (the recorder's side of the wall)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

#: Per-joint signals, in column order: ``<signal>.<joint>``.
JOINT_SIGNALS = ("q", "qd", "y", "qref", "qhat", "tau_cmd", "tau_act", "fhat")


class ColumnRecorder:
    """Fixed-size 2-D blocks, one row per control tick, filled in place.

    Args:
        steps: Number of ticks (rows).
        joints: Joint names ``q1..qn``.
        residuals: Residual names (may be empty).
        fault_ids: Fault ids (may be empty).
    """

    def __init__(
        self, steps: int, joints: Sequence[str], residuals: Sequence[str], fault_ids: Sequence[str]
    ) -> None:
        n, r = len(joints), len(residuals)
        self.joints, self.residuals, self.fault_ids = (
            tuple(joints),
            tuple(residuals),
            tuple(fault_ids),
        )
        self.t = np.zeros(steps)
        self.joint = {name: np.zeros((steps, n)) for name in JOINT_SIGNALS}
        self.residual = np.zeros((steps, r))
        self.threshold = np.zeros((steps, r))
        self.alarm = np.zeros((steps, r), bool)
        self.fault = np.zeros((steps, len(fault_ids)))
        self.rows = 0

    def columns(self) -> dict[str, np.ndarray]:
        """The recorded rows as contract columns (copies, truncated to ``rows``)."""
        k = self.rows
        out: dict[str, np.ndarray] = {"t": self.t[:k].copy()}
        for signal, block in self.joint.items():
            for i, joint in enumerate(self.joints):
                out[f"{signal}.{joint}"] = block[:k, i].copy()
        for i, name in enumerate(self.residuals):
            out[f"residual.{name}"] = self.residual[:k, i].copy()
            out[f"threshold.{name}"] = self.threshold[:k, i].copy()
            out[f"alarm.{name}"] = self.alarm[:k, i].copy()
        for i, fid in enumerate(self.fault_ids):
            out[f"fault.{fid}"] = self.fault[:k, i].copy()
        return out
