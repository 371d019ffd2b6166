"""What the IK adds to the closed loop's cost per step, measured in one run.

Runs ``scenarios/task/triangle_fault_free.yaml`` (anat7, momentum bank, computed torque,
IK at its default 100 Hz) for ``--duration`` seconds of simulated time, with each of the
two solvers, and reports, per control step: the whole loop's wall time, the time spent
in IK solves (``summary.ik_timing``, timed inside the loop), and their ratio to the rest
of the loop (the loop without the IK). The same scenario with the joint-space
reference the IK produced (``qref`` replayed as a ``tool_path``-free run is not a
scenario key, so the rest-of-loop figure is the baseline) is the comparison.

    python benchmarks/bench_task_loop.py [--duration 20] [--repeats 3]

The ratio is the figure issue 13 bounds (≤ 0.5 at the default rate).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from benchmarks.task_tables import TASK, run  # noqa: E402

SCENARIO = TASK / "triangle_fault_free.yaml"


def measure(solver: str, duration: float) -> tuple[float, float, float]:
    """µs per step of the loop, of the IK (amortised), and the IK's ratio to the rest."""
    overrides = {"duration": duration, "ik.solver": solver}
    summary = run(SCENARIO.stem, overrides, stale_ok=solver != "pinv")
    steps, wall = summary["steps"], summary["wall_time"]
    timing = summary["ik_timing"]
    ik = timing["mean_solve_time"] * timing["solves"]
    return 1e6 * wall / steps, 1e6 * ik / steps, ik / (wall - ik)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds")
    parser.add_argument("--repeats", type=int, default=3, help="runs per solver (median)")
    args = parser.parse_args()
    print(f"{SCENARIO.name}, {args.duration:g} s, IK at 100 Hz, median of {args.repeats}")
    print(f"{'solver':<8}{'loop µs/step':>14}{'IK µs/step':>12}{'IK / rest':>11}")
    for solver in ("pinv", "mink"):
        rows = [measure(solver, args.duration) for _ in range(args.repeats)]
        loop, ik, ratio = (statistics.median(r[i] for r in rows) for i in range(3))
        print(f"{solver:<8}{loop:>14.1f}{ik:>12.1f}{ratio:>11.3f}")


if __name__ == "__main__":
    main()
