"""Recording overhead of run.rrd on a 40 s anat5 run, as a ratio measured in one run.

Two baselines, both 40 s of anat5 at 1 kHz (40,000 rows):

- ``runner``: the real closed loop, ``run_scenario`` on scenarios/examples/sensor_bias.yaml
  stretched to 40 s (plant with noise and a sensor fault, STW-TOSM GOS bank, detector,
  PD), against the same plus ``write_recording`` of its columns;
- ``synthetic``: a plain-MuJoCo PD loop filling the contract columns (5 joints, 10
  residuals, 1 fault), the cheapest possible producer of the same columns.

Targets (issue 5): overhead ≤ 15 %, run.rrd ≤ 20 MB.

    RERUN_ANALYTICS=off .venv/bin/python benchmarks/bench_rerun.py [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("RERUN_ANALYTICS", "off")
# The synthetic run is a test fixture; the benchmark measures the recorder on the same run.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from synthetic_run import synthetic_run

from anat_mj.model import build
from anat_mj.record.rerun import write_recording

DURATION = 40.0
OVERHEAD_TARGET, SIZE_TARGET_MB = 0.15, 20.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="best of N for each timing")
    args = parser.parse_args()
    _runner_baseline(args.repeats)
    model = build(trunk=4, wrist=False)
    synthetic_run(model, 0.5)  # warm up MuJoCo and numpy
    sim, rec = [], []
    with tempfile.TemporaryDirectory() as tmp:
        write_recording(Path(tmp) / "warm", model, *_warm(model))
        for k in range(args.repeats):
            t0 = time.perf_counter()
            run = synthetic_run(model, DURATION)
            t1 = time.perf_counter()
            path = write_recording(
                Path(tmp) / f"r{k}", model, run.columns, run.summary, run.scenario_yaml
            )
            t2 = time.perf_counter()
            sim.append(t1 - t0)
            rec.append(t2 - t1)
        size_mb = path.stat().st_size / 1e6
    rows, ncols = len(run.columns["t"]), len(run.columns)
    base, extra = min(sim), min(rec)
    ratio = extra / base
    print(f"[synthetic] rows {rows}, columns {ncols}, model timestep {model.opt.timestep} s")
    print(f"columns only          {base:8.3f} s  (best of {args.repeats})")
    print(f"write_recording       {extra:8.3f} s  (best of {args.repeats})")
    print(f"overhead ratio        {ratio:8.1%}   target <= {OVERHEAD_TARGET:.0%}")
    print(f"run.rrd size          {size_mb:8.2f} MB  target <= {SIZE_TARGET_MB:.0f} MB")
    ok = ratio <= OVERHEAD_TARGET and size_mb <= SIZE_TARGET_MB
    print("targets met" if ok else "TARGETS MISSED")


def _runner_baseline(repeats: int) -> None:
    from anat_mj.config.scenario import read_yaml
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.validate import load_scenario, parse_scenario

    path = Path(__file__).resolve().parent.parent / "scenarios/examples/sensor_bias.yaml"
    data = read_yaml(path)
    data["duration"] = DURATION
    data["faults"][0]["onset"] = 15.0
    scenario = parse_scenario(data, str(path), base_dir=path.parent)
    load_scenario(path)
    sim, rec = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            t0 = time.perf_counter()
            result = run_scenario(scenario)
            t1 = time.perf_counter()
            out = write_recording(
                Path(tmp) / f"r{k}", result.model, result.columns, result.summary, path.read_text()
            )
            t2 = time.perf_counter()
            sim.append(t1 - t0)
            rec.append(t2 - t1)
        size_mb = out.stat().st_size / 1e6
    base, extra = min(sim), min(rec)
    print(
        f"[runner] run_scenario {base:8.3f} s, write_recording {extra:8.3f} s "
        f"(best of {repeats}): overhead {extra / base:6.1%}, run.rrd {size_mb:.2f} MB, "
        f"{len(result.columns)} columns"
    )


def _warm(model):
    run = synthetic_run(model, 0.2)
    return run.columns, run.summary, run.scenario_yaml


if __name__ == "__main__":
    main()
