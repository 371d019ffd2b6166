"""Bit-identity harness: SHA-256 of every recorded column and of the summary, per run.

Runs a fixed list of short scenarios (every controller, observer and scheme, the sensor
and actuator responses, task-space brakes, two banks, a divergence, ``response: none``)
alone (``run_scenario``), together (``run_batch``, one batch per control period) and
together in reversed order, and hashes every result.

Usage
-----
::

    PYTHONPATH=/path/to/base python benchmarks/column_hashes.py --out FILE
    python benchmarks/column_hashes.py --compare FILE

``anat_mj`` is whichever Python finds first (``PYTHONPATH``, else the installed one; its
path is printed), the scenarios those of its tree (``--root DIR`` for another). ``--out``
writes per scenario the status, the solo / batch / reversed columns and summary hashes
and each column's hash; ``--compare`` prints equal/DIFFERENT per scenario and hash. A
column's hash covers its name, dtype, shape and ``np.ascontiguousarray`` bytes; a run's,
the name-sorted column hashes; the summary's, ``json.dumps(summary, sort_keys=True,
default=str)`` without the wall-clock keys (`TIMING_KEYS`). Exit status 1 on a difference
from the reference, or where a batch world differs from its solo run.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

import anat_mj
from anat_mj.loop.batch import run_batch
from anat_mj.loop.runner import run_scenario

#: Summary keys holding wall-clock figures, dropped at every depth (ik_timing's times).
TIMING_KEYS = {"wall_time", "realtime_factor", "mean_solve_time", "share_of_loop"}

D, ON, AUTO = "duration", "faults[0].onset", {"supervisor.response": "auto"}
#: (name, file under scenarios/, overrides, seed); what each covers on the line above.
SCENARIOS: list[tuple[str, str, dict, int]] = [
    # pd, stw_tosmo gos, sensor bias, response auto: jump hold, identification, correction
    ("sensor_bias_auto", "examples/sensor_bias.yaml", {D: 3.5, ON: 2.0}, 2),
    # two banks (stw_tosmo gos + momentum), sensor then actuator fault, pd's loop τ − f̂
    ("mixed_two_banks", "examples/mixed_faults.yaml", {D: 5.0, ON: 2.0, "faults[1].onset": 3.5}, 4),
    # stw_uio dos, loss of effectiveness (undetected by design: below the noise floor)
    ("actuator_loss_stw_uio", "examples/actuator_loss.yaml", {D: 4.0, ON: 2.0}, 3),
    # stw_uio dos (filter 0.5 s), actuator bias isolated, pd's loop τ − f̂ (stw_uio f̂)
    ("stw_uio_actuator_pd_loop", "thesis/ch3_stw_uio_p05_actuator_q3.yaml",
     {D: 4.5, ON: 2.0, **AUTO}, 3),
    # hgo dos, sensor bias, response none (the file's)
    ("hgo_sensor_none", "thesis/ch3_hgo_sensor_q2.yaml", {D: 4.0, ON: 2.5}, 1),
    # hgo_exp dos, sensor bias, response auto
    ("hgo_exp_sensor_auto", "thesis/ch3_hgo_exp_sensor_q3.yaml", {D: 4.0, ON: 2.5, **AUTO}, 5),
    # momentum, actuator bias isolated, pd's loop τ − f̂ (momentum f̂)
    ("momentum_actuator_pd_loop", "thesis/ch3_momentum_actuator_q2.yaml",
     {D: 4.0, ON: 2.0, **AUTO}, 6),
    # stw_tosmo gos (residual output), sensor bias, response auto (the file has reconfigure)
    ("gos_sensor_q4_auto", "thesis/ch4_gos_sensor_q4.yaml",
     {D: 4.0, ON: 2.5, "supervisor": {"response": "auto"}}, 8),
    # smc_ftc, two banks, momentum f̂, compensation isolated
    ("smc_ftc_momentum_isolated", "thesis/ch4_ftc_smc_ftc_momentum_isolated_q2.yaml",
     {D: 4.0, ON: 2.0}, 7),
    # stw_sosm_ftc, stw_tosmo dos f̂, compensation always (the guard undoes a response)
    ("stw_sosm_ftc_always", "thesis/ch4_ftc_stw_sosm_ftc_q2.yaml", {D: 4.0, ON: 2.0}, 7),
    # stw_sosm_ftc, two banks, momentum f̂, compensation isolated (bumpless switch-on)
    ("stw_sosm_ftc_momentum_isolated", "thesis/ch4_ftc_stw_sosm_ftc_momentum_isolated_q3.yaml",
     {D: 4.0, ON: 2.0}, 7),
    # passive smc and stw_sosm (stw_tosmo dos, actuator bias)
    ("smc_passive", "thesis/ch4_ftc_smc_ftc_q1.yaml",
     {D: 3.0, ON: 1.5, "controller": {"type": "smc"}}, 9),
    ("stw_sosm_passive", "thesis/ch4_ftc_stw_sosm_ftc_q4.yaml",
     {D: 3.0, ON: 1.5, "controller": {"type": "stw_sosm"}}, 10),
    # computed torque, stw_tosmo gos, sensor bias, response auto
    ("computed_torque_sensor", "tolerance/sensor_bias_computed_torque.yaml", {D: 3.5, ON: 2.0}, 11),
    # payload (component fault, ramp) on a held reference, no FDI
    ("payload_hold", "examples/payload.yaml", {D: 3.0, ON: 1.5}, 12),
    # task space: tool_path, IK, float then stuck: total failures, brakes, frozen in the IK
    # (the file's onsets: q3 braked at 14.78 s, q6 at 26.82 s; shorter onsets missed q6)
    ("task_trunk6_brakes", "task/trunk6_two_failures.yaml", {D: 27.5}, 0),
    # diverges at 1.503 s: 1e200 rad of sensor noise on q2 under stw_sosm_ftc (BADCTRL)
    ("diverged_sensor_noise", "thesis/ch4_ftc_stw_sosm_ftc_q2.yaml",
     {D: 2.5, ON: 1.5, "faults[0].target": "sensor", "faults[0].type": "noise",
      "faults[0].magnitude": 1e200}, 13),
]  # fmt: skip

#: The hashes compared with the reference.
HASHES = [
    f"{run}_{kind}" for run in ("solo", "batch", "reversed") for kind in ("columns", "summary")
]


def _strip(value: object) -> object:
    if isinstance(value, Mapping):  # a dict, or the typed Summary that reads as one
        return {k: _strip(v) for k, v in value.items() if k not in TIMING_KEYS}
    return [_strip(v) for v in value] if isinstance(value, list) else value


def hash_result(result: object) -> tuple[str, str, dict[str, str]]:
    """(columns hash, summary hash, each column's hash) of one RunResult."""
    per_column = {}
    for name in sorted(result.columns):
        arr = np.ascontiguousarray(result.columns[name])
        h = hashlib.sha256(f"{name}\0{arr.dtype.str}\0{arr.shape}\0".encode())
        h.update(arr.tobytes())
        per_column[name] = h.hexdigest()
    run = hashlib.sha256("".join(f"{k}:{v}\n" for k, v in per_column.items()).encode())
    text = json.dumps(_strip(result.summary), sort_keys=True, default=str)
    return run.hexdigest(), hashlib.sha256(text.encode()).hexdigest(), per_column


def _batches(scenarios: list, seeds: list[int], order: list[int]) -> dict[int, tuple]:
    """run_batch per control period over ``order``: index → (columns, summary) hashes."""
    groups: dict[float, list[int]] = {}
    for i in order:
        period = round(scenarios[i].timestep * scenarios[i].substeps, 12)
        groups.setdefault(period, []).append(i)
    out = {}
    for idx in groups.values():
        results = run_batch([scenarios[i] for i in idx], [seeds[i] for i in idx])
        out.update({i: hash_result(r)[:2] for i, r in zip(idx, results, strict=True)})
    return out


def compute(root: Path) -> dict[str, dict]:
    scenarios = [anat_mj.load(root / "scenarios" / f, overrides=o) for _, f, o, _ in SCENARIOS]
    seeds = [seed for *_, seed in SCENARIOS]
    report: dict[str, dict] = {}
    t0 = time.perf_counter()
    for (name, *_), s, seed in zip(SCENARIOS, scenarios, seeds, strict=True):
        t = time.perf_counter()
        result = run_scenario(s, seed=seed)
        cols, summ, per_column = hash_result(result)
        report[name] = {"status": result.status, "columns": per_column}
        report[name].update(solo_columns=cols, solo_summary=summ)
        print(f"  {name:32s} {result.status:9s} {time.perf_counter() - t:6.2f} s", flush=True)
    t1 = time.perf_counter()
    forward = _batches(scenarios, seeds, list(range(len(scenarios))))
    t2 = time.perf_counter()
    backward = _batches(scenarios, seeds, list(range(len(scenarios)))[::-1])
    t3 = time.perf_counter()
    for i, (name, *_) in enumerate(SCENARIOS):
        report[name]["batch_columns"], report[name]["batch_summary"] = forward[i]
        report[name]["reversed_columns"], report[name]["reversed_summary"] = backward[i]
    print(f"solo {t1 - t0:.1f} s, batch {t2 - t1:.1f} s, reversed batch {t3 - t2:.1f} s")
    return report


def internal_differences(report: dict[str, dict]) -> list[str]:
    """Worlds whose batch or reversed-batch hashes differ from their solo run."""
    bad = []
    for name, r in report.items():
        for kind in ("columns", "summary"):
            for run in ("batch", "reversed"):
                if r[f"{run}_{kind}"] != r[f"solo_{kind}"]:
                    bad.append(f"{name}: {run} {kind} != solo {kind}")
    return bad


def compare(report: dict[str, dict], reference: dict[str, dict]) -> int:
    differences = 0
    print(
        f"{'scenario':32s} {'status':9s} "
        + " ".join(f"{h.replace('reversed', 'rev'):14s}" for h in HASHES)
    )
    for name in sorted(set(report) | set(reference)):
        mine, ref = report.get(name), reference.get(name)
        if mine is None or ref is None:
            print(f"{name:32s} {'missing in ' + ('this run' if mine is None else 'reference')}")
            differences += 1
            continue
        cells = ["equal" if mine[h] == ref[h] else "DIFFERENT" for h in HASHES]
        status = mine["status"] if mine["status"] == ref["status"] else "DIFFERENT"
        differences += cells.count("DIFFERENT") + (status == "DIFFERENT")
        print(f"{name:32s} {status:9s} " + " ".join(f"{c:14s}" for c in cells))
        changed = [c for c in ref["columns"] if mine["columns"].get(c) != ref["columns"][c]]
        changed += [f"+{c}" for c in mine["columns"] if c not in ref["columns"]]
        if changed:
            print(f"    columns differing: {', '.join(changed[:12])}" + " …" * (len(changed) > 12))
    return differences


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write the hashes as JSON")
    parser.add_argument("--compare", type=Path, help="compare with a stored JSON")
    parser.add_argument("--root", type=Path, help="the tree whose scenarios/ are run")
    args = parser.parse_args()
    root = args.root or Path(anat_mj.__file__).resolve().parents[1]
    print(f"anat_mj: {anat_mj.__file__}\nscenarios: {root / 'scenarios'}", flush=True)
    start = time.perf_counter()
    report = compute(root)
    print(f"total {time.perf_counter() - start:.1f} s")
    if args.out:
        args.out.write_text(json.dumps(report, indent=1, sort_keys=True) + "\n")
        print(f"wrote {args.out}")
    failed = internal_differences(report)
    for line in failed:
        print(f"WITHIN THIS RUN: {line}")
    if args.compare:
        n = compare(report, json.loads(args.compare.read_text()))
        print(f"{n} difference(s) from {args.compare}" if n else f"all equal to {args.compare}")
        failed += ["reference"] * bool(n)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
