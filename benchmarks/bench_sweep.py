"""Sweep throughput, -j 2 against -j 1 over the same 8 runs, in one process; and the
up-front validation speed (with and without the build cache).

    .venv/bin/python benchmarks/bench_sweep.py [--duration 10.0] [--validate 500]

Target: -j 2 at least 1.8x the throughput of -j 1 (issue 8). Each measurement
includes starting the worker processes, as a real sweep does.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _sweep(duration: float, count: int):
    from anat_mj.sweep.spec import expand, parse_sweep

    data = {
        "base": str(REPO / "scenarios/examples/sensor_bias.yaml"),
        "set": {"duration": duration, "faults[0].onset": duration / 2, "output.rerun": False},
        "grid": {"faults[0].joint": ["q2", "q3", "q4", "q5"]},
        "seeds": count // 4,
    }
    sweep = parse_sweep(data, "bench.yaml", REPO)
    return sweep, expand(sweep)[0]


def throughput(jobs: int, duration: float) -> float:
    """Runs per second of wall time for 8 runs with ``jobs`` workers."""
    from anat_mj.sweep.driver import SweepOptions, run_sweep

    sweep, points = _sweep(duration, 8)
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = run_sweep(sweep, points, SweepOptions(out=Path(tmp), jobs=jobs, progress=False))
        wall = time.perf_counter() - t0
    assert report.ok == len(points), report
    return len(points) / wall


def validation(n: int) -> tuple[float, float]:
    """ms per distinct scenario: with the build cache, and plain parse_scenario."""
    from anat_mj.scenario import parse_scenario
    from anat_mj.sweep.validate import validate_points

    sweep, _ = _sweep(1.0, 4)
    sweep.random = []
    from anat_mj.sweep.spec import RandomAxis, expand

    sweep.random, sweep.count = [RandomAxis("faults[0].magnitude", "uniform", (0.01, 0.1))], n
    points, _ = expand(sweep)
    stats = validate_points(points, "bench.yaml")
    t0 = time.perf_counter()
    for p in points[:100]:
        parse_scenario(p.scenario, "bench")
    plain = (time.perf_counter() - t0) / 100
    return 1e3 * stats.seconds / stats.distinct, 1e3 * plain


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=10.0, help="simulated s per run")
    parser.add_argument("--validate", type=int, default=250, help="random draws to validate")
    args = parser.parse_args()
    one = throughput(1, args.duration)
    two = throughput(2, args.duration)
    print(
        f"8 runs of {args.duration} s: -j 1 {one:.2f} runs/s, -j 2 {two:.2f} runs/s, "
        f"ratio {two / one:.2f}x (target >= 1.8x)"
    )
    cached, plain = validation(args.validate)
    print(
        f"validation: {cached:.2f} ms per distinct scenario with the build cache, "
        f"{plain:.2f} ms with plain parse_scenario ({plain / cached:.1f}x)"
    )


if __name__ == "__main__":
    main()
