"""The FTC benchmark: a controller scored on a suite split beside ``response: none``
and the fault-free run of every seed (docs/benchmark.md, "The FTC scorecard").

Two sweeps: first the fault-free twin of every (case, seed), whose error band the
summary reports (``recovery_band.band``); then the faulty runs, with the method's
response and with ``supervisor.response: none``, each judged on its twin's band
(``output.recovery_band``): recovered = back within 2× that band for good (to the
end, at least 0.5 s).
"""

from __future__ import annotations

import copy
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.bench.method import Method
from anat_mj.bench.suite import Case, Suite

__all__ = ["RECOVERY_TARGET", "VARIANTS", "WHY", "ftc_scorecard", "ftc_sweeps", "twin_bands"]

#: The recovery time the issue asks of abrupt actuator faults of >= 10 % of the limit [s].
RECOVERY_TARGET = 0.5
#: Each faulty case runs with the method's own response and with none.
VARIANTS = ("method", "none")


def _twin_name(case_id: str) -> str:
    return f"{case_id}#free"


def ftc_sweeps(
    suite: Suite, method: Method, split: str, overrides: dict[str, Any], bands: dict | None
) -> Any:
    """The fault-free twins' sweep (``bands`` None), else the faulty runs' sweep with
    each (case, seed)'s twin band (``bands``: (case id, seed) → band per joint)."""
    from anat_mj.sweeps.spec import parse_sweep

    base = {**copy.deepcopy(suite.base), **copy.deepcopy(overrides)}
    base.setdefault("name", suite.label)
    own = (overrides.get("supervisor") or {}).get("response", "auto")
    names, faults, seeds, responses, band_axis = [], [], [], [], []
    for case, seed, onset in suite.runs(split):
        if case.target is None:
            continue  # the twins are every case's fault-free run
        if bands is None:
            names.append(_twin_name(case.id))
            faults.append([])
            seeds.append(seed)
            continue
        for variant in VARIANTS:
            names.append(f"{case.id}#{variant}")
            faults.append([case.fault(onset)])
            seeds.append(seed)
            responses.append(own if variant == "method" else "none")
            band_axis.append(bands.get((case.id, seed)))  # None: its own pre-fault band
    zipped: dict[str, list[Any]] = {"name": names, "faults": faults, "seed": seeds}
    if bands is not None:
        zipped |= {"supervisor.response": responses, "output.recovery_band": band_axis}
    phase = "free" if bands is None else "faulty"
    data = {"name": f"{suite.label}-{method.name}-{split}-{phase}", "base": base, "zip": zipped}
    return parse_sweep(data, f"{suite.source} [{split}, {phase}]", Path(suite.source).parent)


def twin_bands(rows: Sequence[dict[str, Any]]) -> dict:
    """(case id, seed) → the twin's error band per joint [m or rad], from its row."""
    prefix = "recovery_band.band."
    out = {}
    for r in rows:
        band = {k.removeprefix(prefix): v for k, v in r.items() if k.startswith(prefix)}
        if r.get("status") == "ok" and band and all(v is not None for v in band.values()):
            out[r["name"].removesuffix("#free"), int(r["seed"])] = band
    return out


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "p95": None, "max": None}
    return {
        "median": float(np.median(values)),
        "p95": float(np.percentile(values, 95)),
        "max": float(np.max(values)),
    }


def _figures(rows: list[dict[str, Any]], joint: str, twins: dict) -> dict[str, Any]:
    """One variant's figures over its runs of one class and joint."""
    peaks = [float(r[f"fault0.peak_deviation.{joint}"]) for r in rows
             if r.get(f"fault0.peak_deviation.{joint}") is not None]  # fmt: skip
    recovered = [r for r in rows if r.get("fault0.recovery_status") == "recovered"]
    times = [float(r["fault0.recovery_time"]) for r in recovered]
    ratios = []
    for r in recovered:
        twin = twins.get((r["name"].split("#")[0], int(r["seed"])))
        after = r.get(f"fault0.rmse_after_recovery.{joint}")
        if twin and after is not None and twin.get(f"tracking_rmse.{joint}"):
            ratios.append(float(after) / float(twin[f"tracking_rmse.{joint}"]))
    effort = [float(r[f"fault0.control_effort.{joint}"]) for r in rows
              if r.get(f"fault0.control_effort.{joint}") is not None]  # fmt: skip
    statuses: dict[str, int] = defaultdict(int)
    for r in rows:
        statuses[str(r.get("fault0.recovery_status"))] += 1
    return {
        "runs": len(rows),
        "recovered": len(recovered) / len(rows) if rows else None,
        "within_target": sum(t <= RECOVERY_TARGET for t in times) / len(rows) if rows else None,
        "status": dict(sorted(statuses.items())),
        "peak_deviation": _stats(peaks),
        "recovery_time": _stats(times),
        "rmse_after_recovery_over_fault_free": _stats(ratios),
        "control_effort": _stats(effort),
    }


def ftc_scorecard(
    suite: Suite, rows: Sequence[dict[str, Any]], free_rows: Sequence[dict[str, Any]]
) -> dict[str, Any]:
    """The FTC scorecard mapping of one split: per class and joint, each variant's
    figures; and the abrupt actuator faults' recovery against the 0.5 s target."""
    cases = {c.id: c for c in suite.cases}
    twins = {(r["name"].removesuffix("#free"), int(r["seed"])): r for r in free_rows
             if r.get("status") == "ok"}  # fmt: skip
    groups: dict[tuple[str, str], dict[str, list[dict[str, Any]]]] = defaultdict(
        lambda: defaultdict(list)
    )
    not_ok = 0
    for r in rows:
        case_id, _, variant = r["name"].partition("#")
        case = cases[case_id]
        if r.get("status") != "ok":
            not_ok += 1
            continue
        groups[case.fault_class, case.joint or "tool"][variant].append(r)
    per_class: dict[str, dict[str, Any]] = defaultdict(dict)
    for (cls, joint), by_variant in sorted(groups.items()):
        judged = joint if joint != "tool" else "q1"  # a payload loads the lift most
        per_class[cls][joint] = {
            v: _figures(by_variant.get(v, []), judged, twins) for v in VARIANTS
        }
        free_effort = [twins[key][f"control_effort.{judged}"] for key in twins
                       if key[0].startswith(f"{cls}/{joint}/")
                       and twins[key].get(f"control_effort.{judged}") is not None]  # fmt: skip
        per_class[cls][joint]["fault_free_control_effort"] = _stats(free_effort)
    return {
        "runs": len(rows),
        "fault_free_twins": len(free_rows),
        "not_ok": not_ok,
        "recovery_rule": "back within 2x the fault-free twin's error band and held there to "
        "the end (at least 0.5 s)",
        "per_class": dict(per_class),
        "abrupt_actuator_target": _target(suite, groups, cases),
    }


#: Why a class of abrupt actuator faults is outside the 0.5 s target where it is.
WHY = {
    "actuator.stuck": "the joint's only actuator is frozen: no joint-space law can move it "
    "(the task-space answer is the brake and the redundant trunk, docs/task.md)",
    "actuator.float": "the joint's only actuator is lost: no joint-space law can hold it "
    "(the task-space answer is the brake and the redundant trunk, docs/task.md)",
    "actuator.loss_of_effectiveness": "a share of the command, not of the limit: the "
    "lost torque is small where the command is, and is judged against the same tight band",
}


def _target(suite: Suite, groups: dict, cases: dict[str, Case]) -> dict[str, Any]:
    """Per joint, the method's abrupt actuator bias runs (the faults of >= 10 % of the
    force limit): the share recovered within 0.5 s and the longest recovery; and, per
    other actuator class, how its runs ended and why it is outside the target."""
    out: dict[str, Any] = {"target_s": RECOVERY_TARGET, "per_joint": {}, "other_classes": {}}
    for (cls, joint), by_variant in sorted(groups.items()):
        if not cls.startswith("actuator."):
            continue
        rows = [r for r in by_variant.get("method", [])
                if cases[r["name"].partition("#")[0]].profile == "abrupt"]  # fmt: skip
        if cls != "actuator.bias":
            other = out["other_classes"].setdefault(cls, {"why": WHY.get(cls), "status": {}})
            for r in rows:
                key = _status(r)
                other["status"][key] = other["status"].get(key, 0) + 1
            continue
        entry = out["per_joint"].setdefault(joint, {"runs": 0, "within": 0, "longest": None,
                                                    "misses": {}})  # fmt: skip
        for r in rows:
            entry["runs"] += 1
            key = _status(r)
            if key == "recovered":
                entry["within"] += 1
            else:
                entry["misses"][key] = entry["misses"].get(key, 0) + 1
            t = r.get("fault0.recovery_time")
            if t is not None:
                entry["longest"] = max(entry["longest"] or 0.0, float(t))
    for block in (*out["per_joint"].values(), *out["other_classes"].values()):
        for key in ("misses", "status"):
            if key in block:
                block[key] = dict(sorted(block[key].items()))
    out["met"] = all(e["within"] == e["runs"] for e in out["per_joint"].values())
    return out


def _status(row: dict[str, Any]) -> str:
    """``recovered`` (within the target), ``recovered later``, or the recovery status."""
    status = str(row.get("fault0.recovery_status"))
    if status == "recovered":
        return "recovered" if row["fault0.recovery_time"] <= RECOVERY_TARGET else "recovered later"
    return status
