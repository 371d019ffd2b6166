"""Fault-free noise floor and fault response of the ``momentum`` observer on anat5.

The figures of docs/observers.md, "Generalized-momentum observer". Each run is the
thesis ch3 set-up (``scenarios/thesis/ch3_momentum_fault_free.yaml``: anat5, default
encoder noise and model mismatch, PD on a 0.1 Hz sine) through
:func:`anat_mj.loop.runner.run_scenario`, with the observer's tuning replaced.

    python benchmarks/momentum_floor.py floor --seeds 3 --duration 20
    python benchmarks/momentum_floor.py faults --gain 10 --filter-hz 10

``floor``: max |r_j| over the seeds after the 1 s start-up, per (K, filter, scheme).
``faults``: for additive actuator biases (0.5, 1, 2, 5 N·m on q2..q5; 50, 100, 200 N
on q1) at several onsets, the first alarm and isolation against thresholds calibrated
on fault-free seeds 1000.. (p = 1e-5, margin 1.2, as ``anat-mj calibrate``),
RMSE(f̂ − Δτ) from 0.5 s after onset, and the largest |r_k| / threshold_k over the
other joints k after onset (≥ 1: cross-talk at an alarm level); and the false alarms
of fault-free seeds 0..19.
"""

from __future__ import annotations

import argparse
import copy
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from anat_mj.config.scenario import read_yaml
from anat_mj.fdi.thresholds import calibrate_thresholds
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario

ROOT = Path(__file__).resolve().parent.parent
BASE = ROOT / "scenarios" / "thesis" / "ch3_momentum_fault_free.yaml"
JOINTS = ("q1", "q2", "q3", "q4", "q5")
STARTUP = 1.0


def _mapping(observer: dict, duration: float, threshold=1e30, fault=None) -> dict:
    data = copy.deepcopy(read_yaml(BASE))
    data["duration"] = duration
    data["fdi"]["observer"] = {"type": "momentum", **observer}
    det = data["fdi"]["detector"]
    det.pop("calibration", None)
    det["threshold"] = threshold
    data["faults"] = [fault] if fault else []
    return data


def _run(task):
    data, seed = task
    res = run_scenario(parse_scenario(data, str(BASE)), seed=seed)
    c = res.columns
    names = sorted((k for k in c if k.startswith("residual.")), key=lambda k: k[-1])
    r = np.stack([c[k] for k in names], axis=1)
    keep = c["t"] >= STARTUP
    out = {"status": res.status, "r": r[keep], "summary": res.summary}
    if data["faults"]:
        f = data["faults"][0]
        j = f["joint"]
        sl = c["t"] >= f["onset"] + 0.5
        err = c[f"fhat.{j}"][sl] - (c[f"tau_act.{j}"][sl] - c[f"tau_cmd.{j}"][sl])
        out["rmse"] = float(np.sqrt(np.mean(err**2)))
        others = [i for i, q in enumerate(JOINTS) if q != j]
        after = c["t"] >= f["onset"]
        ratio = (
            np.abs(c_fhat(c)[after][:, others])
            / np.asarray(data["fdi"]["detector"]["threshold"])[others]
        )
        out["cross"] = float(ratio.max())
        del out["r"]
    return out


def c_fhat(c):
    return np.stack([c[f"fhat.{q}"] for q in JOINTS], axis=1)


def floor(args, pool) -> None:
    print("| velocity | filter [Hz] | K [1/s] | max abs r (q1 [N]; q2..q5 [N·m]) |")
    print("|---|---|---|---|")
    for scheme in args.schemes:
        for hz in args.filter_hz:
            for K in args.gain:
                obs = {"gain": K, "velocity_filter_hz": hz, "velocity": scheme}
                obs["matched"] = not args.unmatched
                tasks = [(_mapping(obs, args.duration), 1000 + s) for s in range(args.seeds)]
                res = list(pool.map(_run, tasks))
                mx = np.max([np.abs(x["r"]).max(axis=0) for x in res], axis=0)
                cells = ", ".join(f"{v:.3g}" for v in mx)
                print(f"| {scheme} | {hz:g} | {K:g} | {cells} |", flush=True)


def faults(args, pool) -> None:
    obs = {"gain": args.gain[0], "velocity_filter_hz": args.filter_hz[0]}
    obs["velocity"] = args.schemes[0]
    obs["matched"] = not args.unmatched
    print(f"observer {obs}")
    cal = [(_mapping(obs, 40.0), 1000 + s) for s in range(args.cal_runs)]
    blocks = np.stack([x["r"] for x in pool.map(_run, cal)])
    thr = calibrate_thresholds(blocks, 1e-5, 1.2)
    print("thresholds", np.round(thr, 4).tolist(), "max fault-free", blocks.max(axis=(0, 1)))
    free = [(_mapping(obs, 40.0, thr.tolist()), s) for s in range(args.free_runs)]
    fa = [x["summary"]["false_alarms"] for x in pool.map(_run, free)]
    print(f"false alarms, {args.free_runs} fault-free 40 s seeds 0..: {sum(fa)} ({fa})")
    mags = {"q1": (50.0, 100.0, 200.0)}
    tasks, keys = [], []
    for j in JOINTS:
        for mag in mags.get(j, (0.5, 1.0, 2.0, 5.0)):
            for onset in args.onsets:
                f = {"id": "a", "target": "actuator", "joint": j, "type": "bias"}
                f.update(magnitude=mag, onset=onset)
                tasks.append((_mapping(obs, onset + 4.0, thr.tolist(), f), 0))
                keys.append((j, mag, onset))
    print(
        "| joint | Δτ | onset [s] | detection delay [s] | isolated | RMSE/|Δτ| "
        "| max other |r_k|/c_k |"
    )
    print("|---|---|---|---|---|---|---|")
    for (j, mag, onset), x in zip(keys, pool.map(_run, tasks), strict=True):
        m = x["summary"]["metrics"]["a"]
        iso = m["isolated_as"]
        iso_s = "—" if iso is None else f"{iso['target']} {iso['joint']}"
        d = m["detection_delay"]
        d_s = "—" if d is None else f"{d:.3f}"
        print(
            f"| {j} | {mag:g} | {onset:g} | {d_s} | {iso_s} | {x['rmse'] / mag:.3f} "
            f"| {x['cross']:.3f} |",
            flush=True,
        )


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("what", choices=("floor", "faults"))
    p.add_argument("--gain", type=float, nargs="+", default=[10.0])
    p.add_argument("--filter-hz", type=float, nargs="+", default=[10.0])
    p.add_argument("--schemes", nargs="+", default=["second_order"])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--cal-runs", type=int, default=20)
    p.add_argument("--free-runs", type=int, default=20)
    p.add_argument("--onsets", type=float, nargs="+", default=[2.0, 3.37, 5.1])
    p.add_argument("--unmatched", action="store_true", help="momentum.matched: false")
    p.add_argument("-j", "--jobs", type=int, default=os.cpu_count())
    args = p.parse_args()
    with ProcessPoolExecutor(args.jobs) as pool:
        (floor if args.what == "floor" else faults)(args, pool)


if __name__ == "__main__":
    main()
