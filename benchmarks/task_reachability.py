"""Is the anat7 triangle reachable with one trunk joint braked? A kinematic check.

For the fault-free IK solution of ``scenarios/task/triangle_fault_free.yaml`` (pinv,
100 Hz, no dynamics), each of q2, q3, q4 is frozen at its angle at 13 instants of one
cycle, and the IK then tracks two more cycles with the other joints; the largest
position error of the second cycle says whether the path stays reachable from that
braked angle (inside the ±90° joint limits). ``--side 0.1`` checks the 0.1 m triangle
of the issue (same centre and orientation).

    python benchmarks/task_reachability.py [--side 0.06]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from anat_mj.model import build
from anat_mj.task.ik import PinvSolver
from anat_mj.task.path import ToolPath

Q0 = np.array([0.9, 0.5, -0.8, -0.8, 0.3, 0.0, 0.0])
DT = 0.01


def triangle(model: mujoco.MjModel, side: float) -> np.ndarray:
    """The scenario's triangle (centred on the initial tool position, one vertex toward
    −y) with the given side [m]."""
    data = mujoco.MjData(model)
    data.qpos[:] = Q0
    mujoco.mj_kinematics(model, data)
    centre = data.site("tool").xpos.copy()
    angles = np.deg2rad(270.0 + np.array([0.0, 120.0, 240.0]))
    r = side / np.sqrt(3.0)
    return np.array(
        [[centre[0] + r * np.cos(a), centre[1] + r * np.sin(a), centre[2]] for a in angles]
    )


def track(model, waypoints, q, frozen=frozenset(), cycles=2):
    """The joint path and the largest error [m] over the last cycle."""
    path = ToolPath(waypoints, 0.05, cycles)
    solver = PinvSolver(model, posture=Q0)
    qs, worst = [], 0.0
    for k in range(round(path.duration / DT)):
        step = solver.solve(q, path.sample(k * DT), DT, frozen)
        q = step.q
        qs.append(q.copy())
        if k * DT > (cycles - 1) * path.cycle_duration:
            worst = max(worst, step.position_error)
    return np.array(qs), worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--side", type=float, default=0.06, help="triangle side [m]")
    args = parser.parse_args()
    model = build(3, True, True)
    waypoints = triangle(model, args.side)
    qs, free = track(model, waypoints, Q0.copy())
    cycle = qs[: len(qs) // 2]
    print(f"side {args.side} m, fault-free worst error {1e3 * free:.3f} mm")
    print("| t in cycle [s] | q2 | q3 | q4 | error, q2 braked [mm] | q3 braked | q4 braked |")
    print("|---|---|---|---|---|---|---|")
    for i in np.linspace(0, len(cycle) - 1, 13).astype(int):
        errors = [track(model, waypoints, cycle[i].copy(), frozenset({j}))[1] for j in (1, 2, 3)]
        q = cycle[i]
        cells = " | ".join(f"{1e3 * e:.2f}" for e in errors)
        print(f"| {i * DT:.2f} | {q[1]:.2f} | {q[2]:.2f} | {q[3]:.2f} | {cells} |")


if __name__ == "__main__":
    main()
