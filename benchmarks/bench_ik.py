"""Per-solve cost of the two IK solvers (anat_mj.task.ik) on anat7 and anat5, as µs
and as a ratio to one raw ``mj_step`` of the same arm, in one run: tracking a triangle
(the integrated q fed back), free, with a frozen joint, and with an obstacle nearby.
``--accuracy`` also prints the figures the tests bound: convergence to reachable
targets from the bent pose (100 solves at 100 Hz, free and with q3 or q4 frozen), the
frozen joints' drift, and the triangle's tracking error.

    python benchmarks/bench_ik.py [--solves N] [--repeats R] [--accuracy]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from anat_mj.model.assemble import build_spec
from anat_mj.task.ik import MinkSolver, PinvSolver
from anat_mj.task.obstacles import Sphere, add_to_spec
from anat_mj.task.path import ToolPath

ARMS = {
    "anat7": ({}, np.array([0.9, 0.5, -0.8, -0.8, 0.3, 0.0, 0.0])),
    "anat5": ({"trunk": 4, "wrist": False}, np.array([0.9, 0.5, -0.8, -0.8, 0.3])),
}
DT = 0.01
CASES = {"free": (frozenset(), False), "frozen q3": (frozenset({2}), False),
         "obstacle": (frozenset(), True)}  # fmt: skip


def model(arm: str, obstacle: bool) -> mujoco.MjModel:
    spec = build_spec(**ARMS[arm][0])
    if obstacle:
        add_to_spec(spec, [Sphere([0.22, 0.11, 0.9], 0.02)])
    return spec.compile()


def raw_step(m: mujoco.MjModel, q0: np.ndarray, steps: int) -> float:
    """µs per ``mj_step`` (zero control) of the arm."""
    d = mujoco.MjData(m)
    d.qpos[:] = q0
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    return (time.perf_counter() - t0) / steps * 1e6


def per_solve(solver, q0: np.ndarray, frozen: frozenset[int], solves: int) -> float:
    """µs per ``solve`` while tracking a 4 cm triangle (q fed back)."""
    p0 = solver.tool_position(q0)
    path = ToolPath(p0 + np.array([[0, 0, 0], [0.04, 0, 0], [0, 0.04, 0.02]]), 0.05, 100)
    samples = [path.sample(k * DT) for k in range(solves)]
    q = q0.copy()
    t0 = time.perf_counter()
    for sample in samples:
        q = solver.solve(q, sample, DT, frozen).q
    return (time.perf_counter() - t0) / solves * 1e6


OFFSETS = [(0.05, 0.0, 0.0), (0.0, 0.05, 0.0), (-0.05, 0.03, -0.02)]


def accuracy() -> None:
    """Convergence error, frozen-joint drift and triangle tracking, per arm and solver."""
    print(f"{'arm':6} {'solver':6} {'converged µm':>12} {'drift rad':>10} "
          f"{'track rmse µm':>13} {'track max µm':>12}")  # fmt: skip
    for arm, (_, q0) in ARMS.items():
        m = model(arm, obstacle=False)
        for name, cls in (("pinv", PinvSolver), ("mink", MinkSolver)):
            solver = cls(m)
            p0 = solver.tool_position(q0)
            worst, drift = 0.0, 0.0
            for offset in OFFSETS:
                for frozen in (frozenset(), frozenset({2}), frozenset({3})):
                    target = ToolPath([p0 + offset, p0], 1.0, closed=False).sample(0.0)
                    q = q0.copy()
                    for _ in range(100):
                        q = solver.solve(q, target, DT, frozen).q
                    worst = max(worst, float(np.linalg.norm(solver.tool_position(q) - p0 - offset)))
                    drift = max([drift] + [abs(q[j] - q0[j]) for j in frozen])
            path = ToolPath(p0 + np.array([[0, 0, 0], [0.04, 0, 0], [0, 0.04, 0.02]]), 0.05, 3)
            q, errors = q0.copy(), []
            for k in range(round(path.duration / DT)):
                q = solver.solve(q, path.sample(k * DT), DT).q
                ref = path.sample((k + 1) * DT).position
                errors.append(np.linalg.norm(solver.tool_position(q) - ref))
            e = np.array(errors)
            print(f"{arm:6} {name:6} {worst * 1e6:12.3f} {drift:10.1e} "
                  f"{np.sqrt(np.mean(e**2)) * 1e6:13.2f} {e.max() * 1e6:12.2f}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--solves", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--accuracy", action="store_true", help="also print the accuracy table")
    args = parser.parse_args()
    if args.accuracy:
        accuracy()
    print(f"{'arm':6} {'case':10} {'mj_step µs':>10} {'pinv µs':>8} {'mink µs':>8} "
          f"{'pinv/step':>9} {'mink/step':>9}")  # fmt: skip
    for arm, (_, q0) in ARMS.items():
        for case, (frozen, obstacle) in CASES.items():
            m = model(arm, obstacle)
            step = min(raw_step(m, q0, 20 * args.solves) for _ in range(args.repeats))
            costs = {}
            for name, cls in (("pinv", PinvSolver), ("mink", MinkSolver)):
                solver = cls(m)
                costs[name] = min(
                    per_solve(solver, q0, frozen, args.solves) for _ in range(args.repeats)
                )
            print(
                f"{arm:6} {case:10} {step:10.2f} {costs['pinv']:8.1f} {costs['mink']:8.1f} "
                f"{costs['pinv'] / step:9.1f} {costs['mink'] / step:9.1f}"
            )


if __name__ == "__main__":
    main()
