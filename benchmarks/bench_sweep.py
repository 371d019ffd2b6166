"""Sweep throughput, -j 2 against -j 1 over the same 8 runs, in one process; and the
up-front validation speed (with and without the build cache).

    .venv/bin/python benchmarks/bench_sweep.py [--duration 40.0] [--validate 250]

With ``--lockstep`` it measures issue 16's figures instead: ``--runs`` (64) runs of the
ch4 FTC scenario (``scenarios/thesis/ch4_ftc_stw_sosm_ftc_q3.yaml``, seeds varied) at
-j 1 with ``--batch 1`` and with ``--batch N``, the per world-step cost of each against
raw ``mj_step`` measured in the same process, and -j 2 against -j 1 with batches
(beside the machine ceiling below):

    .venv/bin/python benchmarks/bench_sweep.py --lockstep [--runs 64] [--batch 32] [--duration 5]
        [--repeats 1]

With ``--repeats R`` each of the three sweeps runs R times, interleaved, and the best
of each is kept (this host's speed drifts by tens of percent within minutes).

Target: -j 2 at least 1.8x the throughput of -j 1 (issue 8), on the per-run path
(``--batch 1``, as issue 8 measured it); the same at the default ``--batch`` is printed
beside it (8 runs are one batch of 8 at -j 1 but two of 4 at -j 2, which are slower
per run, so that ratio is lower by construction). Each measurement includes starting
the worker processes, as a real sweep does. The default run length
is the thesis scenarios' 40 s.

The same run also measures the machine's own ceiling: one run of the same scenario in
one process, then in two independent processes at once (no sweep code, no I/O). Two
vCPUs that share a physical core, or a host that throttles them, cap any -j 2 speed-up
below 2x; the sweep's ratio is only meaningful against that ceiling, so both are
printed.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _sweep(duration: float, count: int):
    from anat_mj.sweeps.spec import expand, parse_sweep

    data = {
        "base": str(REPO / "scenarios/examples/sensor_bias.yaml"),
        "set": {"duration": duration, "faults[0].onset": duration / 2, "output.rerun": False},
        "grid": {"faults[0].joint": ["q2", "q3", "q4", "q5"]},
        "seeds": count // 4,
    }
    sweep = parse_sweep(data, "bench.yaml", REPO)
    return sweep, expand(sweep)[0]


def throughput(jobs: int, duration: float, batch: int | None = 1) -> float:
    """Runs per second of wall time for 8 runs with ``jobs`` workers, at ``--batch``
    ``batch`` (None: the default)."""
    from anat_mj.sweeps.driver import SweepOptions, run_sweep

    sweep, points = _sweep(duration, 8)
    extra = {} if batch is None else {"batch": batch}
    with tempfile.TemporaryDirectory() as tmp:
        options = SweepOptions(out=Path(tmp), jobs=jobs, progress=False, **extra)
        t0 = time.perf_counter()
        report = run_sweep(sweep, points, options)
        wall = time.perf_counter() - t0
    assert report.ok == len(points), report
    return len(points) / wall


def _solo(scenario: dict) -> float:
    """Seconds for one run_scenario of ``scenario`` in this process (no sweep code)."""
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.validate import parse_scenario

    parsed = parse_scenario(scenario, "bench")
    t0 = time.perf_counter()
    run_scenario(parsed)
    return time.perf_counter() - t0


def machine_ceiling(duration: float) -> float:
    """Throughput of the same run in two independent processes at once over one.

    No sweep code, no I/O: only the machine's ability to run two CPU-bound runs side by
    side, best of 2. Each process runs once first, so imports and model compilation are
    excluded.
    """
    import multiprocessing as mp

    _, points = _sweep(duration, 4)
    task = points[0].scenario
    with mp.get_context("spawn").Pool(2) as pool:
        pool.map(_solo, [task, task], chunksize=1)  # warm both processes
        best = 0.0
        for _ in range(2):  # best of 2: the ceiling, not a typical pair
            one = pool.apply(_solo, (task,))
            t0 = time.perf_counter()
            pool.map(_solo, [task, task], chunksize=1)
            best = max(best, 2 * one / (time.perf_counter() - t0))
    return best


def validation(n: int) -> tuple[float, float]:
    """ms per distinct scenario: as the sweep validates (model build cache warm), and
    with the cache cleared before every parse (a compile per scenario)."""
    from anat_mj.loop.validate import parse_scenario
    from anat_mj.model.assemble import _compiled
    from anat_mj.sweeps.spec import RandomAxis, expand
    from anat_mj.sweeps.validate import validate_points

    sweep, _ = _sweep(1.0, 4)
    sweep.random, sweep.count = [RandomAxis("faults[0].magnitude", "uniform", (0.01, 0.1))], n
    points, _ = expand(sweep)
    stats = validate_points(points, "bench.yaml")
    t0 = time.perf_counter()
    for p in points[:100]:
        _compiled.cache_clear()
        parse_scenario(p.scenario, "bench")
    uncached = (time.perf_counter() - t0) / 100
    return 1e3 * stats.seconds / stats.distinct, 1e3 * uncached


FTC = REPO / "scenarios/thesis/ch4_ftc_stw_sosm_ftc_q3.yaml"


def _ftc_sweep(duration: float, runs: int):
    from anat_mj.sweeps.spec import expand, parse_sweep

    data = {
        "base": str(FTC),
        "set": {"duration": duration, "faults[0].onset": duration / 2, "output.rerun": False},
        "seeds": runs,
    }
    sweep = parse_sweep(data, "bench_lockstep.yaml", REPO)
    return sweep, expand(sweep)[0]


def _raw_step_us(steps: int = 20_000) -> float:
    import mujoco

    from anat_mj.config.scenario import read_yaml
    from anat_mj.loop.build import build_run
    from anat_mj.loop.validate import parse_scenario

    built = build_run(parse_scenario(read_yaml(FTC), FTC.name, base_dir=FTC.parent), 0)
    model = built.plant.model
    data = mujoco.MjData(model)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return (time.perf_counter() - t0) / steps * 1e6


def lockstep(runs: int, batch: int, duration: float, repeats: int = 1) -> None:
    """Issue 16's figures: --batch 1 against --batch N at -j 1, and -j 2 against -j 1."""
    from anat_mj.sweeps.driver import SweepOptions, run_sweep

    sweep, points = _ftc_sweep(duration, runs)
    steps = round(duration / 0.001)

    def wall(jobs: int, size: int) -> float:
        with tempfile.TemporaryDirectory() as tmp:
            options = SweepOptions(out=Path(tmp), jobs=jobs, progress=False, batch=size)
            t0 = time.perf_counter()
            report = run_sweep(sweep, points, options)
            elapsed = time.perf_counter() - t0
        assert report.ok == len(points), report
        return elapsed

    # raw mj_step between the sweeps, and each sweep's best of ``repeats`` interleaved
    # rounds: the host's speed drifts within minutes
    raws, ones, batches, twos = [_raw_step_us()], [], [], []
    for _ in range(repeats):
        ones.append(wall(1, 1))
        raws.append(_raw_step_us())
        batches.append(wall(1, batch))
        raws.append(_raw_step_us())
        twos.append(wall(2, batch))
        raws.append(_raw_step_us())
    raw, one, batched, two = min(raws), min(ones), min(batches), min(twos)
    per_one = one / (runs * steps) * 1e6
    per_batch = batched / (runs * steps) * 1e6
    print(f"{runs} runs of {FTC.name}, {duration} s each; raw mj_step {raw:.2f} µs")
    print(f"-j 1 --batch 1:  {per_one:7.2f} µs per run-step   ({per_one / raw:5.2f}× raw)")
    print(
        f"-j 1 --batch {batch}: {per_batch:7.2f} µs per world-step ({per_batch / raw:5.2f}× raw, "
        f"target ≤ 5); throughput {one / batched:.2f}× --batch 1 (target ≥ 3)"
    )
    print(f"-j 2 --batch {batch}: {batched / two:.2f}× -j 1 --batch {batch} (target ≥ 1.8)")
    ceiling = machine_ceiling(duration)
    print(
        f"machine ceiling (one run in 2 independent processes / 1): {ceiling:.2f}×; "
        f"-j 2 reaches {batched / two / ceiling:.0%} of it"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--duration", type=float, default=None, help="simulated s per run")
    parser.add_argument("--validate", type=int, default=250, help="random draws to validate")
    parser.add_argument("--lockstep", action="store_true", help="issue 16's batch figures")
    parser.add_argument("--runs", type=int, default=64, help="runs of the --lockstep sweep")
    parser.add_argument("--batch", type=int, default=32, help="--batch of the --lockstep sweep")
    parser.add_argument(
        "--repeats", type=int, default=1, help="interleaved rounds of the --lockstep sweeps"
    )
    args = parser.parse_args()
    if args.lockstep:
        lockstep(args.runs, args.batch, args.duration or 5.0, args.repeats)
        return
    args.duration = args.duration or 40.0
    one = throughput(1, args.duration)
    two = throughput(2, args.duration)
    ceiling = machine_ceiling(args.duration)
    print(
        f"8 runs of {args.duration} s, --batch 1: -j 1 {one:.2f} runs/s, -j 2 {two:.2f} "
        f"runs/s, ratio {two / one:.2f}x (target >= 1.8x)"
    )
    print(
        f"machine ceiling (the same run in 2 independent processes / 1): {ceiling:.2f}x; "
        f"the sweep reaches {two / one / ceiling:.0%} of it"
    )
    # the default --batch is lowered to one batch per worker: 8 runs go as one batch of
    # 8 at -j 1 and two of 4 at -j 2, and a batch of 8 is faster per run than one of 4
    one_b, two_b = throughput(1, args.duration, None), throughput(2, args.duration, None)
    print(
        f"default --batch: -j 1 {one_b:.2f} runs/s (one batch of 8), -j 2 {two_b:.2f} "
        f"runs/s (two of 4), ratio {two_b / one_b:.2f}x"
    )
    cached, plain = validation(args.validate)
    print(
        f"validation: {cached:.2f} ms per distinct scenario with the build cache, "
        f"{plain:.2f} ms compiling the model each time ({plain / cached:.1f}x)"
    )


if __name__ == "__main__":
    main()
