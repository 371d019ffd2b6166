"""Lockstep batches (issue 16): per world-step cost of ``run_batch`` against the same runs
one by one, both against raw ``mj_step`` on the same model, in one run.

    python benchmarks/bench_batch.py [--worlds 16] [--duration 5.0] [--repeats 3] [--scenario F]

The worlds are the heaviest thesis loop, ``scenarios/thesis/ch4_ftc_stw_sosm_ftc_q3.yaml``
(STW-TOSM bank, detector, supervisor, STW-SOSM-FTC), with seeds 0…W−1 and the fault at
half the duration. Issue 16's targets: per world-step ≤ 5× raw, throughput ≥ 3× the runs one by
one. The batch steps the worlds as one world axis (anat_mj.loop.lockstep: one instance of
each stage for all worlds), evaluates their nominal models in one C call per stage and steps
their physics in one C call per tick (docs/sweeps.md); each plant's step preparation stays per
world in Python.
``ANAT_MJ_NATIVE=0`` measures the same without the C libraries. The rounds are
interleaved and the best of each kept: this host's speed drifts by tens of percent
within minutes.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from anat_mj.config.scenario import read_yaml  # noqa: E402
from anat_mj.loop.batch import run_batch  # noqa: E402
from anat_mj.loop.runner import run_scenario  # noqa: E402
from anat_mj.loop.validate import parse_scenario  # noqa: E402

SCENARIO = REPO / "scenarios" / "thesis" / "ch4_ftc_stw_sosm_ftc_q3.yaml"


def raw_step_us(model: mujoco.MjModel, steps: int = 20_000) -> float:
    """µs per ``mj_step`` of the plant's model (no callbacks, no stages)."""
    d = mujoco.MjData(model)
    mujoco.mj_resetData(model, d)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, d)
    return (time.perf_counter() - t0) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=16)
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3, help="interleaved rounds (best kept)")
    parser.add_argument("--scenario", type=Path, default=SCENARIO, help="another scenario")
    args = parser.parse_args()
    data = read_yaml(args.scenario)
    data["duration"] = args.duration
    data["faults"][0]["onset"] = args.duration / 2
    scenario = parse_scenario(data, args.scenario.name, base_dir=args.scenario.parent)
    seeds = list(range(args.worlds))
    world_steps = args.worlds * scenario.steps

    run_scenario(scenario, 0)  # imports, compilation and caches out of the timing
    raws, solos, batches = [], [], []
    for _ in range(args.repeats):  # interleaved: a noisy host slows both alike
        t0 = time.perf_counter()
        solo = [run_scenario(scenario, seed) for seed in seeds]
        solos.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        batch = run_batch([scenario] * args.worlds, seeds)
        batches.append(time.perf_counter() - t0)
        raws.append(raw_step_us(solo[0].model))
        for a, b in zip(solo, batch, strict=True):
            assert np.array_equal(a.columns["q.q3"], b.columns["q.q3"])  # the same runs
    raw = min(raws)
    per_solo = min(solos) / world_steps * 1e6
    per_batch = min(batches) / world_steps * 1e6
    print(
        f"{args.worlds} worlds × {scenario.steps} steps of {SCENARIO.name}, best of {args.repeats}"
    )
    print(f"raw mj_step:              {raw:7.2f} µs")
    print(f"one by one, per step:     {per_solo:7.2f} µs  ({per_solo / raw:5.2f}× raw)")
    print(
        f"lockstep, per world-step: {per_batch:7.2f} µs  ({per_batch / raw:5.2f}× raw, target ≤ 5)"
    )
    print(f"throughput, lockstep / one by one: {per_solo / per_batch:.2f}×  (target ≥ 3)")


if __name__ == "__main__":
    main()
