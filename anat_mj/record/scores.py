"""Threshold-free detection scores of a run, from its recorded residuals (per run).

A detector with thresholds h_r and persistence P alarms on residual r at tick k when
|r(t)| > h_r at every tick of the persistence window ending at k. Scaling every
threshold by λ, it alarms when λ < s_r(k), where

    s_r(k) = min over the window of |r(t)| / h_r(t)        (a running minimum)

so the largest λ at which the run alarms is the **peak score** max_k max_r s_r(k). A
receiver operating curve over λ compares the peak scores of faulty runs (over the
ticks from the fault's onset to its end, on its signature residuals) with those of
fault-free runs (over the ticks after the detector's startup, on every residual):
its area is the AUROC per run (anat_mj.bench, docs/benchmark.md).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from anat_mj.faults import FaultSpec
from anat_mj.record.metrics import any_alarm, signature_residuals

__all__ = ["normalised_residuals", "peak_score", "run_scores"]


def normalised_residuals(columns: Mapping[str, np.ndarray], residuals: Sequence[str]) -> np.ndarray:
    """(T, r) |residual| / threshold; 0 where a threshold is not a positive finite number."""
    t = np.asarray(columns["t"])
    out = np.zeros((t.size, len(residuals)))
    for i, r in enumerate(residuals):
        h = np.asarray(columns.get(f"threshold.{r}", np.full(t.size, np.nan)), float)
        value = np.abs(np.asarray(columns[f"residual.{r}"], float))
        ok = np.isfinite(h) & (h > 0) & np.isfinite(value)
        out[ok, i] = value[ok] / h[ok]
    return out


def peak_score(s: np.ndarray, ticks: np.ndarray, window: int) -> float | None:
    """max over the rows k in ``ticks`` (bool (T,), every row of the window ending at k
    in it too) and the columns of the running minimum of ``s`` (T, r) over ``window``
    rows; None when no row qualifies."""
    if s.shape[1] == 0 or s.shape[0] < window:
        return None
    lows = np.lib.stride_tricks.sliding_window_view(s, window, axis=0).min(axis=-1)
    inside = np.lib.stride_tricks.sliding_window_view(ticks, window).all(axis=-1)
    if not inside.any():
        return None
    return float(lows[inside].max())


def run_scores(
    columns: Mapping[str, np.ndarray],
    faults: Sequence[FaultSpec],
    residual_rows: Mapping[str, Mapping[str, Any]] | None,
    period: float,
    persistence: float = 0.0,
    startup: float = 0.0,
    score_from: float | None = None,
) -> dict[str, Any]:
    """The summary's fault-free figures and per fault id its scores.

    The fault-free ticks are those from the detector's ``startup`` on and before the
    first fault's onset (every tick from startup on in a run without faults): after an
    onset, a residual still shows the fault while its profile is 0 (between an
    intermittent fault's on-windows, while it settles after an end), so an alarm there
    is no false alarm.

    Parameters
    ----------
    columns : mapping
        The run's recorded columns.
    faults : sequence of FaultSpec
        The faults that started, with their actual onsets [s].
    residual_rows : mapping, optional
        Each residual's bank target and signature joints (the summary's
        ``residual_signatures``).
    period : float
        Control period [s].
    persistence, startup : float
        The detector's persistence and startup [s].
    score_from : float, optional
        Where the fault-free peak score's window starts [s] (default ``startup``):
        the benchmark sets a fault-free run's drawn onset, so that its window is as
        long as a faulty run's from its onset.

    Returns
    -------
    dict
        ``fault_free_time`` [s], ``fault_free_alarms`` (rising edges of "some
        residual in alarm" on those ticks), ``fault_free_peak_score`` (every
        residual, from ``score_from`` on), and per fault id ``peak_score`` (its
        signature residuals: the detection as credited; None where no residual can
        see it) and ``detection_score`` (every residual: whether anything alarms).
    """
    t = np.asarray(columns["t"])
    residuals = [k.removeprefix("residual.") for k in columns if k.startswith("residual.")]
    first = min((f.onset for f in faults), default=math.inf)
    quiet = (t >= startup - 1e-12) & (t < first - 1e-12)
    alarm = any_alarm(columns)
    rising = alarm & ~np.r_[False, alarm[:-1]]
    out: dict[str, Any] = {
        "fault_free_time": float(np.count_nonzero(quiet) * period),
        "fault_free_alarms": int(np.count_nonzero(rising & quiet)),
    }
    s = normalised_residuals(columns, residuals)
    window = max(1, math.ceil(persistence / period - 1e-9))
    scored = quiet if score_from is None else quiet & (t >= score_from - 1e-12)
    out["fault_free_peak_score"] = peak_score(s, scored, window)
    peaks: dict[str, float | None] = {}
    anything: dict[str, float | None] = {}
    for f in faults:
        on = (t >= f.onset - 1e-12) & (t < (math.inf if f.end is None else f.end))
        own = [residuals.index(r) for r in signature_residuals(f, residuals, residual_rows)]
        peaks[str(f.id)] = peak_score(s[:, own], on, window)
        anything[str(f.id)] = peak_score(s, on, window)
    out["peak_score"] = peaks
    out["detection_score"] = anything
    return out
