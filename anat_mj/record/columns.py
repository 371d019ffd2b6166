"""Preallocated per-tick columns of W worlds stepped together (the recorder's side of
the wall). A single run is W = 1."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["JOINT_SIGNALS", "ColumnRecorder"]

#: Per-joint signals, in column order: ``<signal>.<joint>``.
JOINT_SIGNALS = ("q", "qd", "y", "qref", "qhat", "tau_cmd", "tau_act", "fhat")


class ColumnRecorder:
    """Fixed-size blocks, one row per control tick and a world axis, filled in place.

    Args:
        steps: Number of ticks (rows): the longest world's.
        joints: Joint names ``q1..qn`` (every world's).
        residuals: Residual names (may be empty; every world's).
        fault_ids: Each world's fault ids (may be empty).

    Attributes:
        t: (steps,) tick times [s] (every world's: they step in lockstep).
        joint: Signal → (steps, W, n) block, one per :data:`JOINT_SIGNALS`.
        residual, threshold: (steps, W, r).
        alarm: (steps, W, r) bool.
        fault: Each world's (steps, faults) fault profiles β ∈ [0, 1].
        rows: Each world's rows recorded.
    """

    def __init__(
        self,
        steps: int,
        joints: Sequence[str],
        residuals: Sequence[str],
        fault_ids: Sequence[Sequence[str]],
    ) -> None:
        W, n, r = len(fault_ids), len(joints), len(residuals)
        self.joints, self.residuals = tuple(joints), tuple(residuals)
        self.fault_ids = [tuple(ids) for ids in fault_ids]
        self.t = np.zeros(steps)
        self.joint = {name: np.zeros((steps, W, n)) for name in JOINT_SIGNALS}
        self.residual = np.zeros((steps, W, r))
        self.threshold = np.zeros((steps, W, r))
        self.alarm = np.zeros((steps, W, r), bool)
        self.fault = [np.zeros((steps, len(ids))) for ids in self.fault_ids]
        self.rows = [0] * W

    def columns(self, world: int = 0) -> dict[str, np.ndarray]:
        """One world's recorded rows as contract columns (copies, truncated to its
        ``rows``)."""
        k, w = self.rows[world], world
        out: dict[str, np.ndarray] = {"t": self.t[:k].copy()}
        for signal, block in self.joint.items():
            for i, joint in enumerate(self.joints):
                out[f"{signal}.{joint}"] = block[:k, w, i].copy()
        for i, name in enumerate(self.residuals):
            out[f"residual.{name}"] = self.residual[:k, w, i].copy()
            out[f"threshold.{name}"] = self.threshold[:k, w, i].copy()
            out[f"alarm.{name}"] = self.alarm[:k, w, i].copy()
        for i, fid in enumerate(self.fault_ids[w]):
            out[f"fault.{fid}"] = self.fault[w][:k, i].copy()
        return out
