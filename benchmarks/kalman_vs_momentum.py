"""The Kalman innovation test (``kalman``) beside the momentum observer on the same
scenarios and seeds (docs/observers.md, "kalman"): detection and isolation delays of
an actuator bias, and false alarms on fault-free runs, each with its own committed
calibration (scenarios/thesis/ch3_{momentum,kalman}_fault_free.calibration.json).

    PYTHONPATH=. python benchmarks/kalman_vs_momentum.py --fault-seeds 0-9 \
        --free-seeds 0-19 --free-duration 40 -j 2

A fault on another joint: ``--joint q2 --magnitude 2`` (the q3 scenario with its
fault moved; 50 N is the lift's 10 %). ``--cost`` times both observers' updates
instead (process time per tick and world, W = 1 and 8, on tests/test_observers_sim.py's
recorded run: run from the repository root).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from anat_mj.analysis.thesis_fdi import THESIS_DIR, run_one, scaled

__all__ = ["cost", "main", "tasks"]

OBSERVERS = ("momentum", "kalman")


def _seeds(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


def tasks(args: argparse.Namespace) -> list[tuple[str, str, tuple[str, dict, int]]]:
    """(observer, "fault" | "free", run_one's task) for every run."""
    out = []
    for obs in OBSERVERS:
        path = THESIS_DIR / f"ch3_{obs}_actuator_q3.yaml"
        for seed in _seeds(args.fault_seeds):
            data = scaled(path, args.fault_duration, args.onset)
            fault = data["faults"][0]
            fault.update(
                joint=args.joint, magnitude=args.magnitude, id=f"actuator_bias_{args.joint}"
            )
            out.append((obs, "fault", (str(path), data, seed)))
        free = THESIS_DIR / f"ch3_{obs}_fault_free.yaml"
        for seed in _seeds(args.free_seeds):
            out.append((obs, "free", (str(free), scaled(free, args.free_duration), seed)))
    return out


def cost(ticks: int = 2000) -> None:
    """Print each observer's process time per update and world [ms], W = 1 and 8."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from test_observers_sim import nominal, simulate

    from anat_mj.model.nominal import NominalStack
    from anat_mj.observers import OBSERVERS as CLASSES

    run = simulate(ticks * 1e-3)
    for W in (1, 8):
        stack = NominalStack([nominal() for _ in range(W)])
        Y, T = (np.repeat(a[:, None], W, axis=1) for a in (run.y, run.tau))
        for name in OBSERVERS:
            obs = CLASSES[name]()
            obs.reset(stack, Y[0].copy(), np.zeros_like(Y[0]))
            t0 = time.process_time()
            for k in range(ticks):
                obs.update(k * 1e-3, Y[k], T[k])
            ms = (time.process_time() - t0) / ticks / W * 1e3
            print(f"W = {W}: {name} {ms:.4f} ms per tick and world")


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fault-seeds", default="0-9", help="first-last (0-9)")
    p.add_argument("--free-seeds", default="0-19", help="first-last (0-19)")
    p.add_argument("--fault-duration", type=float, default=6.0, help="[s] (6)")
    p.add_argument("--free-duration", type=float, default=40.0, help="[s] (40)")
    p.add_argument("--onset", type=float, default=3.0, help="[s] (3)")
    p.add_argument("--joint", default="q3")
    p.add_argument("--magnitude", type=float, default=2.0, help="[N or N·m] (2)")
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--cost", action="store_true", help="time the updates instead")
    args = p.parse_args(argv)
    if args.cost:
        cost()
        return
    plan = tasks(args)
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        done = list(pool.map(run_one, [t for _, _, t in plan]))
    print(f"fault: {args.joint} bias {args.magnitude:g} at {args.onset:g} s; seeds "
          f"{args.fault_seeds}; fault-free: seeds {args.free_seeds}, "
          f"{args.free_duration:g} s")  # fmt: skip
    print("| observer | detected | isolated correctly | other residuals fired | detection delay "
          "[s] median (min–max) | isolation delay [s] median | false alarms (fault-free) "
          "| fault-free hours | wall [s/run] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|")
    for obs in OBSERVERS:
        rows = [r for (o, kind, _), r in zip(plan, done, strict=True) if o == obs]
        kinds = [kind for o, kind, _ in plan if o == obs]
        fault = [r for r, k in zip(rows, kinds, strict=True) if k == "fault"]
        free = [r for r, k in zip(rows, kinds, strict=True) if k == "free"]
        m = [r["metrics"] for r in fault]
        det = [x["detection_delay"] for x in m if x["detected"]]
        iso = [x["isolation_delay"] for x in m if x["isolation_correct"]]
        others = sum(1 for x in m if len(x["residuals_fired"]) > 1)
        hours = sum(r["steps"] for r in free) * 1e-3 / 3600  # dt = 1 ms
        wall = np.mean([r["wall"] for r in rows])
        d = f"{np.median(det):.3f} ({min(det):.3f}–{max(det):.3f})" if det else "–"
        i = f"{np.median(iso):.3f}" if iso else "–"
        fa = sum(r["false_alarms"] for r in free)
        print(f"| {obs} | {len(det)}/{len(m)} | {len(iso)}/{len(m)} | {others} | {d} | {i} | "
              f"{fa} in {len(free)} runs | {hours:.3f} | {wall:.1f} |")  # fmt: skip


if __name__ == "__main__":
    main()
