"""Offline measurement of ε̄, the bound of the STW-TOSM estimation error (eq. 4.29).

ε = (Δ + φ) − ẑ_eq in acceleration units [rad/s² or m/s²]: the part of the unknown
input that u_c = −M ẑ_eq leaves for u_s to reject. It needs ground truth, so it is
measured on the recorder's side, never inside a stage:

    z_true[k] = q̈[k] − M_n(q[k])⁻¹ (τ_cmd[k] − h_n(q[k], q̇[k]))
    ẑ[k]      = M_n(y[k+1])⁻¹ f̂[k+1]        (the estimate formed after tick k)

with q̈[k] = (q̇[k+1] − q̇[k]) / dt from the true velocity columns and M_n, h_n the
run's own nominal model (captured by :class:`NominalProbe`, which wraps the run's
controller unchanged). ε̄ per joint is a high quantile of |ε| after the observer's
start-up: a max would be set by the single ticks where Coulomb friction flips sign,
which no observer with bounded gains follows.

Run: ``python -m anat_mj.analysis.control_calibration SCENARIO.yaml [--seeds N]``.
"""

from __future__ import annotations

import argparse
from typing import Any, ClassVar

import numpy as np

from anat_mj.model.nominal import NominalModel
from anat_mj.stages import ControlInput, Controller

__all__ = ["NominalProbe", "estimation_error", "main", "measure_epsilon_bar"]

#: Quantile of |ε| taken as ε̄.
QUANTILE = 0.999


class NominalProbe(Controller):
    """A pass-through controller that keeps a handle on the run's nominal model.

    Args:
        inner: Registry name of the controller to run.
        **params: Its parameters.
    """

    #: The nominal model of the most recent reset (offline use only).
    last_nominal: ClassVar[NominalModel | None] = None

    def __init__(self, inner: str = "stw_sosm_ftc", **params: Any) -> None:
        from anat_mj.control import CONTROLLERS

        self.inner = CONTROLLERS[inner](**params)

    def reset(self, nominal: NominalModel) -> None:
        NominalProbe.last_nominal = nominal
        self.inner.reset(nominal)

    def compute(self, u: ControlInput) -> np.ndarray:
        return self.inner.compute(u)


def estimation_error(columns: dict[str, np.ndarray], nominal: NominalModel) -> np.ndarray:
    """(T − 1, n) ε = z_true − ẑ per tick, from a run's columns and nominal model."""
    joints = nominal.joint_names
    dt = nominal.dt

    def block(key: str) -> np.ndarray:
        return np.stack([columns[f"{key}.{j}"] for j in joints], axis=1)

    q, qd, y, tau, fhat = (block(k) for k in ("q", "qd", "y", "tau_cmd", "fhat"))
    steps = len(q) - 1
    eps = np.empty((steps, nominal.n))
    for k in range(steps):
        M, h = nominal.dynamics(q[k], qd[k])
        z_true = (qd[k + 1] - qd[k]) / dt - np.linalg.solve(M, tau[k] - h)
        My = nominal.mass_matrix(y[k + 1])
        eps[k] = z_true - np.linalg.solve(My, fhat[k + 1])
    return eps


def measure_epsilon_bar(
    doc: dict[str, Any], seeds: list[int], settle: float = 2.0, quantile: float = QUANTILE
) -> dict[str, Any]:
    """Run a scenario (its controller wrapped in :class:`NominalProbe`) per seed and
    return ε̄ per joint, the quantile over all seeds' ticks after ``settle`` [s].

    Args:
        doc: The scenario mapping, as read from YAML.
        seeds: The seeds to run.
        settle: Observer start-up excluded from the statistics [s].
        quantile: The quantile of |ε| reported as ε̄.
    """
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.validate import parse_scenario

    doc = dict(doc)
    ctrl = dict(doc.get("controller") or {"type": "pd"})
    doc["controller"] = {"type": f"{__name__}:NominalProbe", "inner": ctrl.pop("type"), **ctrl}
    probe = parse_scenario(doc, str(doc.get("name")))
    samples, peaks = [], []
    for seed in seeds:
        result = run_scenario(probe, seed=seed)
        eps = estimation_error(result.columns, NominalProbe.last_nominal)
        t = np.asarray(result.columns["t"])[:-1]
        e = np.abs(eps[t >= settle])
        samples.append(e)
        peaks.append(e.max(axis=0))
    allv = np.concatenate(samples)
    joints = NominalProbe.last_nominal.joint_names
    return {
        "quantile": quantile,
        "seeds": seeds,
        "epsilon_bar": dict(zip(joints, np.quantile(allv, quantile, axis=0).tolist(), strict=True)),
        "max": dict(zip(joints, np.max(peaks, axis=0).tolist(), strict=True)),
        "rms": dict(zip(joints, np.sqrt((allv**2).mean(axis=0)).tolist(), strict=True)),
    }


def main(argv: list[str] | None = None) -> int:
    """Print ε̄ per joint for a fault-free scenario."""
    import yaml

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario")
    p.add_argument("--seeds", type=int, default=3)
    args = p.parse_args(argv)
    with open(args.scenario, encoding="utf-8") as fh:
        doc = yaml.safe_load(fh)
    seed = int(doc.get("seed", 0))
    out = measure_epsilon_bar(doc, list(range(seed, seed + args.seeds)))
    for key in ("epsilon_bar", "max", "rms"):
        print(key, {j: round(v, 4) for j, v in out[key].items()})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
