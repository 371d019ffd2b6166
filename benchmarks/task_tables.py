"""The result tables of docs/task.md ("Results"), measured on MuJoCo with each
scenario's default noise and model mismatch (seed 0), printed as Markdown.

    python benchmarks/task_tables.py [--jobs 2] [--only failures,trunk6,obstacle,solvers,rule]
    python benchmarks/task_tables.py --only variants   # seeds, onsets, partial faults

- ``failures``: the anat7 triangle fault-free, and with each of q2-q4 stuck and floating,
  with the redundancy response (auto) and with ``response: none``;
- ``trunk6``: the six-module trunk losing two motors, auto / none / fault-free;
- ``obstacle``: the post beside the trunk, with and without avoidance;
- ``solvers``: pinv and mink on the same runs (tool error and cost per solve); the mink
  runs use the pinv-calibrated thresholds (the fingerprint names ``ik.solver``: the
  calibration is allowed stale there, and the same residual distribution is assumed);
- ``rule``: the total-failure rule's verdict on total and partial actuator faults;
- ``variants`` (not in the default set): the failures on seeds 1-3, at other onsets,
  and other partial faults.
"""

from __future__ import annotations

import argparse
import copy
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
TASK = ROOT / "scenarios" / "task"


def run(name: str, overrides: dict[str, Any], stale_ok: bool = False) -> dict[str, Any]:
    """One run's summary (overrides: key path → value)."""
    import anat_mj
    from anat_mj.config.limits import Checks
    from anat_mj.config.yaml_io import read_yaml
    from anat_mj.loop.validate import parse_scenario
    from anat_mj.sweeps.keypath import set_path

    path = TASK / f"{name}.yaml"
    data = read_yaml(path)
    for key, value in overrides.items():
        set_path(data, key, copy.deepcopy(value))
    checks = Checks(stale_calibration="warn" if stale_ok else "refuse", warn=False)
    scenario = parse_scenario(data, str(path), base_dir=path.parent, checks=checks)
    return anat_mj.run(scenario).summary.to_dict()


def _job(args: tuple[str, str, dict[str, Any], bool]) -> tuple[str, str, dict[str, Any]]:
    name, label, overrides, stale_ok = args
    return name, label, run(name, overrides, stale_ok)


def mm(value: Any) -> str:
    return "–" if value is None else f"{1e3 * value:.2f}"


def task_row(name: str, label: str, s: dict[str, Any]) -> str:
    t = s["task"]
    brakes = ", ".join(f"{b['joint']} @ {b['time']:.3f} s" for b in s.get("brakes") or []) or "–"
    return (
        f"| {name} | {label} | {mm(t['tool_rmse'])} | {mm(t['tool_max_error'])} | "
        f"{mm(t['tool_rmse_post_fault'])} | {'yes' if t['completed'] else 'no'} | "
        f"{mm(t['iso_ap_max'])} | {mm(t['iso_rp_max'])} | {brakes} |"
    )


HEADER = (
    "| scenario | variant | tool RMSE [mm] | max [mm] | RMSE post-fault [mm] | completed "
    "(5 mm) | AP max [mm] | RP max [mm] | brakes |\n|---|---|---|---|---|---|---|---|---|"
)
NONE = {"supervisor.response": "none"}
FREE = {"faults": []}


def failures() -> list[tuple[str, str, dict[str, Any], bool]]:
    jobs = [("triangle_fault_free", "fault-free", {}, False)]
    for kind in ("stuck", "float"):
        for j in ("q2", "q3", "q4"):
            name = f"triangle_{kind}_{j}"
            jobs += [(name, "auto", {}, False), (name, "none", NONE, False)]
    return jobs


def trunk6() -> list[tuple[str, str, dict[str, Any], bool]]:
    name = "trunk6_two_failures"
    variants = (("auto", {}), ("none", NONE), ("fault-free", FREE))
    return [(name, label, overrides, False) for label, overrides in variants]


def obstacle() -> list[tuple[str, str, dict[str, Any], bool]]:
    name = "triangle_obstacle"
    return [
        (name, "avoidance", {}, False),
        (name, "no avoidance", {"ik.avoid_obstacles": False}, False),
        (name, "mink, avoidance", {"ik.solver": "mink"}, False),
        (name, "mink, no avoidance", {"ik.solver": "mink", "ik.avoid_obstacles": False}, False),
    ]


def solvers() -> list[tuple[str, str, dict[str, Any], bool]]:
    jobs = []
    for name in ("triangle_fault_free", "triangle_float_q3", "trunk6_two_failures"):
        for solver in ("pinv", "mink"):
            jobs.append((name, solver, {"ik.solver": solver}, solver == "mink"))
    return jobs


FAULTS = {
    "float": {"type": "float"},
    "stuck": {"type": "stuck"},
    "bias +0.3 N·m": {"type": "bias", "magnitude": 0.3},
    "bias −1 N·m": {"type": "bias", "magnitude": -1.0},
    "loss 50 %": {"type": "loss_of_effectiveness", "magnitude": 0.5},
    "loss 80 %": {"type": "loss_of_effectiveness", "magnitude": 0.8},
}


def rule() -> list[tuple[str, str, dict[str, Any], bool]]:
    jobs = []
    for j in ("q2", "q3", "q4"):
        for label, fault in FAULTS.items():
            spec = {"id": "f", "target": "actuator", "joint": j, "onset": 16.7, **fault}
            jobs.append(("triangle_float_q3", f"{j} {label}", {"faults": [spec]}, False))
    return jobs


def variants() -> list[tuple[str, str, dict[str, Any], bool]]:
    """Not tuned on: other seeds, other onsets (q3, q4: reachable from anywhere), other
    partial faults."""
    jobs = []
    for seed in (1, 2, 3):
        for kind in ("float", "stuck"):
            for j in ("q2", "q3", "q4"):
                jobs.append((f"triangle_{kind}_{j}", f"seed {seed}", {"seed": seed}, False))
    for onset in (13.0, 15.0, 18.5, 21.1):
        for kind in ("float", "stuck"):
            for j in ("q3", "q4"):
                over = {"faults[0].onset": onset}
                jobs.append((f"triangle_{kind}_{j}", f"onset {onset} s", over, False))
    partial = (
        {"type": "bias", "magnitude": 0.5},
        {"type": "bias", "magnitude": -0.3},
        {"type": "loss_of_effectiveness", "magnitude": 0.6},
    )
    for seed in (1, 2):
        for j in ("q2", "q3", "q4"):
            for fault in partial:
                spec = {"id": "f", "target": "actuator", "joint": j, "onset": 16.7, **fault}
                label = f"{j} {fault['type']} {fault['magnitude']}, seed {seed}"
                jobs.append(("triangle_float_q3", label, {"seed": seed, "faults": [spec]}, False))
    return jobs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--only", default="failures,trunk6,obstacle,solvers,rule")
    args = parser.parse_args()
    tables = {
        "failures": failures,
        "trunk6": trunk6,
        "obstacle": obstacle,
        "solvers": solvers,
        "rule": rule,
        "variants": variants,
    }
    for key in args.only.split(","):
        jobs = tables[key]()
        with ProcessPoolExecutor(args.jobs) as pool:
            results = list(pool.map(_job, jobs))
        print(f"\n### {key}\n")
        if key == "variants":
            print("| scenario | variant | braked | RMSE post-fault [mm] | completed | reachable |")
            print("|---|---|---|---|---|---|")
            for name, label, s in results:
                t = s["task"]
                print(
                    f"| {name} | {label} | {', '.join(t['braked']) or '–'} | "
                    f"{mm(t['tool_rmse_post_fault'])} | {'yes' if t['completed'] else 'no'} | "
                    f"{'yes' if t['reachable'] else 'no'} |"
                )
        elif key in ("failures", "trunk6"):
            print(HEADER)
            for name, label, s in results:
                print(task_row(name, label, s))
        elif key == "obstacle":
            print(
                "| variant | tool RMSE [mm] | max [mm] | completed | min obstacle distance [mm] "
                "| contact ticks |\n|---|---|---|---|---|---|"
            )
            for _, label, s in results:
                t = s["task"]
                print(
                    f"| {label} | {mm(t['tool_rmse'])} | {mm(t['tool_max_error'])} | "
                    f"{'yes' if t['completed'] else 'no'} | {mm(t['min_obstacle_distance'])} "
                    f"| {t['obstacle_contact_ticks']} |"
                )
        elif key == "solvers":
            print(
                "| scenario | solver | tool RMSE [mm] | RMSE post-fault [mm] | completed | "
                "µs per solve | IK share of loop |\n|---|---|---|---|---|---|---|"
            )
            for name, label, s in results:
                t, k = s["task"], s["ik_timing"]
                print(
                    f"| {name} | {label} | {mm(t['tool_rmse'])} | "
                    f"{mm(t['tool_rmse_post_fault'])} | {'yes' if t['completed'] else 'no'} "
                    f"| {1e6 * k['mean_solve_time']:.0f} "
                    f"| {k['share_of_loop']:.3f} |"
                )
        else:
            print(
                "| fault (onset 16.7 s) | last verdict | its error growth over 0.1 s | a "
                "(delivered/commanded) | braked | tool RMSE post-fault [mm] |\n"
                "|---|---|---|---|---|---|"
            )
            for _, label, s in results:
                j = label.split()[0]
                tested = [e for e in s["responses"] if e["joint"] == j and "identified" in e]
                first = tested[-1] if tested else {}  # the last verdict (tests repeat)
                a = first.get("actuation_gain")
                a_text = "–" if a is None or a != a else f"{a:.2f}"
                g = first.get("error_growth")
                g_text = "–" if g is None else f"{g:.2f}"
                verdict = first.get("identified", "not isolated")
                print(
                    f"| {label} | {verdict} | {g_text} | {a_text} | "
                    f"{', '.join(s['task']['braked']) or '–'} | "
                    f"{mm(s['task']['tool_rmse_post_fault'])} |"
                )


if __name__ == "__main__":
    main()
