"""Thresholds: fixed, from the bound of eq. 4.23, or calibrated on fault-free runs.

A calibration file sits next to its scenario (``<scenario>.calibration.json``) and
maps residual names to thresholds, with its provenance (seeds, duration, target rate)
and the fingerprint of the scenario it was made for (anat_mj/config/fingerprint.py).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.config.params import refuse_booleans
from anat_mj.errors import ScenarioError
from anat_mj.model.nominal import NominalModel

__all__ = [
    "calibrate_thresholds",
    "calibration_path",
    "eq423_bound",
    "load_calibration",
    "resolve_thresholds",
    "save_calibration",
]

CALIBRATION_VERSION = 1


def calibrate_thresholds(
    residuals: np.ndarray, target_false_alarm_rate: float, margin: float = 1.0
) -> np.ndarray:
    """Per-residual thresholds from fault-free traces.

    The threshold of residual k is ``margin ×`` the (1 − p) empirical quantile of its
    samples, so a fresh fault-free sample exceeds it with probability ≈ p when
    ``margin = 1`` (before persistence, which lowers the alarm rate further).

    Args:
        residuals: (T, r) samples, or (runs, T, r) stacked runs, fault-free.
        target_false_alarm_rate: p, the per-sample exceedance probability, in (0, 1).
        margin: Multiplier ≥ 1 applied on top of the quantile.

    Returns:
        (r,) thresholds, in the residuals' units.
    """
    r = np.asarray(residuals, dtype=float)
    if r.ndim == 3:
        r = r.reshape(-1, r.shape[-1])
    if r.ndim != 2 or r.shape[0] < 2:
        raise ScenarioError(f"calibrate_thresholds: expected (T, r) samples, got {r.shape}")
    p = target_false_alarm_rate
    if not (isinstance(p, (int, float)) and 0 < p < 1):
        raise ScenarioError(
            f"calibrate_thresholds.target_false_alarm_rate: expected (0, 1), got {p!r}"
        )
    if not (isinstance(margin, (int, float)) and margin >= 1):
        raise ScenarioError(f"calibrate_thresholds.margin: expected a number >= 1, got {margin!r}")
    if r.shape[0] * p < 1:
        raise ScenarioError(
            f"calibrate_thresholds: {r.shape[0]} samples cannot resolve a rate of {p:g}; "
            f"expected at least {int(np.ceil(1 / p))}"
        )
    return margin * np.quantile(r, 1.0 - p, axis=0, method="higher")


def calibration_path(scenario: str | Path) -> Path:
    """``<dir>/<stem>.calibration.json`` for ``<dir>/<stem>.yaml``."""
    s = Path(scenario)
    return s.with_name(f"{s.stem}.calibration.json")


def save_calibration(
    path: str | Path,
    names: Sequence[str],
    thresholds: np.ndarray,
    *,
    seeds: Sequence[int],
    duration: float,
    target_false_alarm_rate: float,
    margin: float,
    fingerprint: dict[str, Any] | None = None,
    **provenance: Any,
) -> Path:
    """Write a calibration file: residual name → threshold, where it came from, and
    the fingerprint of the scenario it holds for (left out when None)."""
    th = np.asarray(thresholds, dtype=float)
    if th.shape != (len(names),):
        raise ScenarioError(f"save_calibration: {len(names)} names but thresholds {th.shape}")
    doc = {
        "version": CALIBRATION_VERSION,
        "thresholds": {n: float(v) for n, v in zip(names, th, strict=True)},
        "provenance": {
            "seeds": [int(s) for s in seeds],
            "duration": float(duration),
            "target_false_alarm_rate": float(target_false_alarm_rate),
            "margin": float(margin),
            **provenance,
        },
    }
    if fingerprint is not None:
        doc["fingerprint"] = fingerprint
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n")
    tmp.replace(p)  # never leave a half-written calibration behind
    return p


def _as_float(value: Any) -> float | None:
    """``value`` as a float, or None for a boolean or what ``float`` refuses."""
    if isinstance(value, bool):
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def load_calibration(path: str | Path, names: Sequence[str]) -> np.ndarray:
    """(r,) thresholds for ``names`` from a calibration file; every name must be there.

    Raises:
        ScenarioError: Naming the file and its key (``thresholds.<name>``).
    """
    if not isinstance(path, str | os.PathLike):
        raise ScenarioError(f"calibration: expected a file name, got {path!r}")
    p = Path(path)
    if not p.is_file():
        found = "a directory" if p.is_dir() else "no such file"
        raise ScenarioError(f"{p}: expected a calibration file (anat-mj calibrate), got {found}")
    try:
        doc = json.loads(p.read_text())
    except RecursionError:
        raise ScenarioError(f"{p}: expected a calibration file in JSON (nested too deep)") from None
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"{p}: expected a calibration file in JSON ({exc})") from None
    table = doc.get("thresholds") if isinstance(doc, dict) else None
    if not isinstance(doc, dict) or "thresholds" not in doc:
        raise ScenarioError(f"{p}: thresholds: missing; expected a JSON object with 'thresholds'")
    if not isinstance(table, dict):
        raise ScenarioError(
            f"{p}: thresholds: expected a mapping of residual name → threshold, got {table!r}"
        )
    missing = [n for n in names if n not in table]
    if missing:
        raise ScenarioError(
            f"{p}: thresholds: missing residual(s) {missing}; the file has {sorted(table)}"
        )
    values = [_as_float(table[n]) for n in names]
    for n, v in zip(names, values, strict=True):
        # >= 0: calibrate writes 0 for a residual that never left zero
        if v is None or not math.isfinite(v) or v < 0:
            raise ScenarioError(f"{p}: thresholds.{n}: expected a number >= 0, got {table[n]!r}")
    return np.array(values, dtype=float)


def resolve_thresholds(
    value: float | Sequence[float] | Mapping[str, float], names: Sequence[str]
) -> np.ndarray:
    """Fixed thresholds: one number for all, one per residual, or a name → value map."""
    r = len(names)
    if isinstance(value, Mapping):
        missing = [n for n in names if n not in value]
        if missing:
            raise ScenarioError(f"fdi.threshold: missing residual(s) {missing}")
        bad = {n: value[n] for n in names if _as_float(value[n]) is None}
        if bad:
            raise ScenarioError(f"fdi.threshold: expected a number per residual, got {bad}")
        arr = np.array([_as_float(value[n]) for n in names], dtype=float)
    else:
        refuse_booleans("fdi.threshold", value)
        try:
            arr = np.broadcast_to(np.asarray(value, dtype=float), (r,)).copy()
        except (TypeError, ValueError) as exc:
            raise ScenarioError(
                f"fdi.threshold: expected a number, {r} numbers or a map, got {value!r}"
            ) from exc
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ScenarioError(f"fdi.threshold: expected finite values > 0, got {arr.tolist()}")
    return arr


def eq423_bound(
    nominal: NominalModel,
    *,
    mass_error: float,
    qd_max: float | Sequence[float],
    qdd_max: float | Sequence[float],
    damping_error: float | Sequence[float] = 0.0,
    friction: float | Sequence[float] = 0.0,
    samples: int = 256,
    seed: int = 0,
) -> np.ndarray:
    """Δ̄ of eq. 4.23 in torque units: a bound on |η_i| = |(n − n̂)_i| over the workspace.

    ``|η_i| ≤ mass_error · (Σ_j |M_ij(q)| q̈max_j + |G_i(q)|) + Δd_i q̇max_i + friction_i``, maximised
    over ``samples`` random configurations within the joint ranges (±π where
    unlimited). For the ``fault`` residual |Δτ̂| this is z_th of eq. 4.23.

    Args:
        nominal: The nominal model (its M(q) scales the inertial term).
        mass_error: Relative error of the inertial parameters (0.05 for 5 %).
        qd_max: Velocity bound per joint [m/s or rad/s].
        qdd_max: Acceleration bound per joint [m/s² or rad/s²].
        damping_error: Viscous damping uncertainty per joint [N·s/m or N·m·s/rad].
        friction: Unmodelled Coulomb friction per joint [N or N·m].
        samples: Configurations sampled.
        seed: Sampling seed.
    """
    n = nominal.n
    lo, hi = np.where(np.isfinite(nominal.q_range), nominal.q_range, (-np.pi, np.pi)).T
    qdd = np.broadcast_to(np.asarray(qdd_max, dtype=float), (n,))
    rng = np.random.default_rng(seed)
    worst = np.zeros(n)
    zero = np.zeros(n)
    for q in rng.uniform(lo, hi, size=(samples, n)):
        inertial = np.abs(nominal.mass_matrix(q)) @ qdd
        inertial += np.abs(nominal.bias_forces(q, zero))  # gravity scales with the masses
        np.maximum(worst, inertial, out=worst)
    qd = np.broadcast_to(np.asarray(qd_max, dtype=float), (n,))
    return mass_error * worst + np.asarray(damping_error) * qd + np.asarray(friction)
