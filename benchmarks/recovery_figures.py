"""The fault-tolerance figures of one scenario beside its baselines (docs/metrics.md,
"Fault tolerance").

Runs the scenario three ways on the same seed: with the supervisor's response, with
``supervisor: {response: none}``, and fault-free. For each fault and each faulty run it
prints the figures of the summary (judged on the run's own pre-fault band) and again
judged on the fault-free run's band (what ``anat-mj bench`` passes), for the fault's
joint: peak deviation, recovery time or status, RMSE after recovery, control effort,
and the tightest band the error held for 0.5 s after the onset (the limit a recovery
would need).

    python benchmarks/recovery_figures.py scenarios/tolerance/actuator_bias_computed_torque.yaml
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

import anat_mj
from anat_mj.faults import FaultSpec
from anat_mj.record.recovery import recovery_metrics

__all__ = ["main"]


def _held(result: Any, joint: str, onset: float, ticks: int) -> float | None:
    """The smallest max |e| of the joint over any ``ticks`` ticks after the onset."""
    c = result.columns
    e = np.abs(c[f"qref.{joint}"] - c[f"q.{joint}"])[c["t"] >= onset]
    if e.size < ticks:
        return None
    return float(np.lib.stride_tricks.sliding_window_view(e, ticks).max(axis=1).min())


def _cells(m: dict[str, Any], joint: str) -> str:
    time = "-" if m["recovery_time"] is None else f"{m['recovery_time']:.3f} s"
    rmse = "-" if m["rmse_after_recovery"] is None else f"{m['rmse_after_recovery'][joint]:.4g}"
    return f"{time:>9} {m['recovery_status']:<16} {rmse:>10}"


def main() -> None:
    """Print the table (module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario")
    parser.add_argument("--seed", type=int, default=None)
    args = parser.parse_args()
    ways = {"response": {}, "none": {"supervisor.response": "none"}, "fault-free": {"faults": []}}
    runs = {k: anat_mj.run(args.scenario, seed=args.seed, overrides=v) for k, v in ways.items()}
    free = runs["fault-free"].summary
    ticks = round(0.5 / float(np.median(np.diff(runs["fault-free"].columns["t"]))))
    print(
        f"{free['scenario']}, seed {free['seed']}; fault-free band {free['recovery_band']['band']}"
    )
    faults = [FaultSpec(**f) for f in runs["response"].summary["faults"]]
    for fault in faults:
        j, fid = fault.joint or free["joints"][0], str(fault.id)
        print(f"\n{fid} (onset {fault.onset} s), joint {j} [m or rad; effort N·m or N]")
        print(f"{'run':<11}{'peak':>9}{'effort':>9}{'held 0.5 s':>11}   own band: time status"
              f" rmse_after   fault-free band: time status rmse_after")  # fmt: skip
        for name in ("response", "none"):
            r = runs[name]
            own = r.summary["metrics"][fid]
            start = r.summary["recovery_band"]["start"] or 0.0
            band = free["recovery_band"]["band"]
            judged = recovery_metrics(r.columns, r.summary.joints, faults, start, band=band)
            ref = judged["metrics"][fid]
            held = _held(r, j, fault.onset, ticks)
            print(f"{name:<11}{own['peak_deviation'][j]:>9.4g}{own['control_effort'][j]:>9.4g}"
                  f"{'-' if held is None else format(held, '.3g'):>11}   {_cells(own, j)}"
                  f"   {_cells(ref, j)}")  # fmt: skip
            limit = r.summary["recovery_band"]["limit"]
            own_limit = "-" if limit is None else format(limit[j], ".3g")
            ref_limit = format(judged["recovery_band"]["limit"][j], ".3g")
            print(f"{'':<11}limit {j}: own band {own_limit}, fault-free band {ref_limit}")


if __name__ == "__main__":
    main()
