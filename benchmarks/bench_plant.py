"""Per-step cost of raw ``mj_step`` on anat5 vs the plant with encoder noise and three
active faults (sensor bias, actuator loss of effectiveness, component friction), in
one run. Target: plant / raw <= 3. The plant runs with MuJoCo's hooks in C (the
default, anat_mj.plant.native) and, interleaved in the same run, with the Python
callbacks (``ANAT_MJ_NATIVE=0``): both give the same readings.

    python benchmarks/bench_plant.py [--steps N] [--repeats R]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from anat_mj.faults import FaultSpec
from anat_mj.model import build
from anat_mj.plant import EncoderConfig, Plant
from anat_mj.plant.native import native_status

Q0 = np.array([0.9, 0.3, -0.2, 0.1, 0.05])
TAU = np.array([290.0, 0.5, -0.3, 0.2, 0.1])
FAULTS = [
    FaultSpec(target="sensor", joint="q2", type="bias", magnitude=0.01, onset=0.0),
    FaultSpec(
        target="actuator", joint="q3", type="loss_of_effectiveness", magnitude=0.5, onset=0.0
    ),
    FaultSpec(target="component", joint="q4", type="friction", magnitude=0.2, onset=0.0),
]


def raw(m: mujoco.MjModel, steps: int) -> float:
    """µs per ``ctrl = τ; mj_step`` on the unmodified model."""
    d = mujoco.MjData(m)
    d.qpos[:] = Q0
    t0 = time.perf_counter()
    for _ in range(steps):
        d.ctrl[:] = TAU
        mujoco.mj_step(m, d)
    return (time.perf_counter() - t0) / steps * 1e6


def plant(m: mujoco.MjModel, steps: int, native: bool = True) -> float:
    """µs per ``Plant.step`` with noise (MJCF defaults), quantization and FAULTS, with the
    C hooks or the Python callbacks."""
    os.environ["ANAT_MJ_NATIVE"] = "1" if native else "0"
    enc = EncoderConfig(bias_walk_std=1e-4)
    with Plant(m, FAULTS, enc, rng=np.random.default_rng(0)) as p:
        p.reset(Q0)
        t0 = time.perf_counter()
        for _ in range(steps):
            p.step(TAU)
        assert p.truth.beta.min() == 1.0  # all three faults active throughout
        return (time.perf_counter() - t0) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    m = build(trunk=4, wrist=False)
    os.environ["ANAT_MJ_NATIVE"] = "1"
    status = native_status()
    raw(m, 1000), plant(m, 1000), plant(m, 1000, native=False)  # warm up
    raws, plants, pythons = [], [], []
    for _ in range(args.repeats):  # interleaved, best of: robust to a noisy machine
        raws.append(raw(m, args.steps))
        plants.append(plant(m, args.steps))
        pythons.append(plant(m, args.steps, native=False))
    r, p, py = min(raws), min(plants), min(pythons)
    print(f"anat5, {args.steps} steps x {args.repeats} repeats (best), mujoco {mujoco.__version__}")
    print(f"callbacks: {status}")
    print(f"raw mj_step:                       {r:7.2f} us/step")
    print(f"plant, noise + 3 faults:           {p:7.2f} us/step")
    print(f"ratio:                             {p / r:7.2f}x  (target <= 3x)")
    print(f"same plant, Python callbacks:      {py:7.2f} us/step  ({py / r:.2f}x raw)")


if __name__ == "__main__":
    main()
