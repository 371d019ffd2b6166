"""The Kalman innovation test (``kalman``) beside the momentum observer on the same
scenarios and seeds (docs/observers.md, "kalman"): detection and isolation delays of
an actuator bias, and false alarms on fault-free runs, each with its own committed
calibration (scenarios/thesis/ch3_{momentum,kalman}_fault_free.calibration.json).

    PYTHONPATH=. python benchmarks/kalman_vs_momentum.py --fault-seeds 0-9 \
        --free-seeds 0-19 --free-duration 40 -j 2

A fault on another joint: ``--joint q2 --magnitude 2`` (the q3 scenario with its
fault moved; 50 N is the lift's 10 %). ``--cost`` times both observers' updates
instead (process time per tick and world, W = 1 and 8, on tests/test_observers_sim.py's
recorded run: run from the repository root). ``--crosstalk 0.5 2 2 2 2`` prints, for
that ``process_noise``, each rotary fault's residual and the other joints' largest
residual after the onset over their fault-free 8 s maximum (seed 0; no detector:
threshold 100), and the fault-free var(e_j/√S_jj).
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

__all__ = ["cost", "crosstalk", "main", "tasks"]

OBSERVERS = ("momentum", "kalman")


def _seeds(text: str) -> list[int]:
    if text == "none":
        return []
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


def _probe_run(sigma: list[float], joint: str | None, duration: float):
    """(t, (T, 5) residuals, (T, 5) ν) of a ch3 run with the kalman probe observer."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    import kalman_probe

    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.validate import parse_scenario

    path = THESIS_DIR / "ch3_kalman_actuator_q3.yaml"
    data = scaled(path, duration)
    if joint is None:
        data.pop("faults")
    else:
        data["faults"][0]["joint"] = joint
    data["fdi"]["observer"] = {"type": "kalman_probe:ProbeKalman", "process_noise": sigma}
    data["fdi"]["detector"] = {"type": "threshold", "threshold": 100.0, "startup": 1.0}
    kalman_probe.clear()
    c = run_scenario(parse_scenario(data, str(path))).columns
    R = np.stack([c[f"residual.kalman.tau{j}"] for j in range(1, 6)], axis=1)
    return c["t"], R, np.array(kalman_probe.NU)[:, 0]


def crosstalk(sigma: list[float]) -> None:
    """Print the cross-talk figures of docs/observers.md for one process noise."""
    t, R, nu = _probe_run(sigma, None, 8.0)
    free = R[t > 1.0].max(axis=0)
    print(f"process_noise {sigma}: fault-free max {free.round(2).tolist()}, "
          f"var(nu) {nu[t > 1.0].var(axis=0).round(3).tolist()}")  # fmt: skip
    for joint in ("q2", "q3", "q4", "q5"):
        t, R, _ = _probe_run(sigma, joint, 4.0)
        i, after = int(joint[1]) - 1, t >= 3.0
        others = np.delete(R[after].max(axis=0) / free, i)
        print(f"{joint} 2 N·m: own {R[t > 3.5, i].mean() / free[i]:.2f}x, others max "
              f"{others.round(2).tolist()}x their fault-free max")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fault-seeds", default="0-9", help="first-last (0-9)")
    p.add_argument("--free-seeds", default="0-19", help="first-last (0-19), or none")
    p.add_argument("--fault-duration", type=float, default=6.0, help="[s] (6)")
    p.add_argument("--free-duration", type=float, default=40.0, help="[s] (40)")
    p.add_argument("--onset", type=float, default=3.0, help="[s] (3)")
    p.add_argument("--joint", default="q3")
    p.add_argument("--magnitude", type=float, default=2.0, help="[N or N·m] (2)")
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--cost", action="store_true", help="time the updates instead")
    p.add_argument("--crosstalk", type=float, nargs=5, help="cross-talk of a process noise")
    args = p.parse_args(argv)
    if args.cost:
        cost()
        return
    if args.crosstalk:
        crosstalk(list(args.crosstalk))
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
