"""The FDI scorecard of a detector on a suite split, from the split's run rows
(docs/benchmark.md defines every figure and its formula).

Everything here is a pure function of the rows and the suite's cases, so the same
rows give the same scorecard, byte for byte.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np

from anat_mj.bench.suite import Case, Suite

__all__ = [
    "MAX_FALSE_ALARMS_PER_HOUR",
    "MIN_DETECTION_RATE",
    "auprc",
    "auroc",
    "fdi_scorecard",
]

#: The minimum detectable fault is detected in at least this share of its runs ...
MIN_DETECTION_RATE = 0.95
#: ... by a detector with at most this many false alarms per hour of fault-free time.
MAX_FALSE_ALARMS_PER_HOUR = 1.0


def auroc(positives: Sequence[float], negatives: Sequence[float]) -> float | None:
    """Area under the ROC curve: P(score of a positive > score of a negative), ties
    counted one half (the Mann–Whitney statistic); None without both classes."""
    pos, neg = np.asarray(positives, float), np.sort(np.asarray(negatives, float))
    if not pos.size or not neg.size:
        return None
    below = np.searchsorted(neg, pos, side="left")
    ties = np.searchsorted(neg, pos, side="right") - below
    return float((below + 0.5 * ties).sum() / (pos.size * neg.size))


def auprc(positives: Sequence[float], negatives: Sequence[float]) -> float | None:
    """Average precision, Σ_k (R_k − R_{k−1}) P_k over the distinct score thresholds
    from the highest down (a tie enters as one step); None without positives."""
    pos, neg = np.asarray(positives, float), np.asarray(negatives, float)
    if not pos.size:
        return None
    scores = np.concatenate([pos, neg])
    labels = np.concatenate([np.ones(pos.size), np.zeros(neg.size)])
    ap, recall_prev = 0.0, 0.0
    for threshold in np.unique(scores)[::-1]:
        chosen = scores >= threshold
        tp = float(labels[chosen].sum())
        recall = tp / pos.size
        ap += (recall - recall_prev) * tp / float(chosen.sum())
        recall_prev = recall
    return ap


def _score(value: Any) -> float:
    """A peak score (a fault-free run without residuals scores 0)."""
    return 0.0 if value is None else float(value)


def _delays(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"delay_median": None, "delay_p95": None}
    return {
        "delay_median": float(np.median(values)),
        "delay_p95": float(np.percentile(values, 95)),
    }


def _false_alarms(rows: list[dict[str, Any]], free: set[int]) -> dict[str, Any]:
    """False alarms per hour over every run's fault-free time, and over the fault-free
    runs alone."""
    out = {}
    for key, chosen in (("all_runs", range(len(rows))), ("fault_free_runs", sorted(free))):
        alarms = sum(int(rows[i].get("fault_free_alarms") or 0) for i in chosen)
        seconds = sum(float(rows[i].get("fault_free_time") or 0.0) for i in chosen)
        out[key] = {
            "false_alarms": alarms,
            "fault_free_hours": seconds / 3600.0,
            "per_hour": alarms / (seconds / 3600.0) if seconds > 0 else None,
        }
    return out


def _truth(case: Case) -> str:
    return f"{case.target}/{case.joint or 'tool'}"


def fdi_scorecard(suite: Suite, rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The scorecard mapping (written as scorecard.json) of one split's rows."""
    cases = {c.id: c for c in suite.cases}
    ok = [r for r in rows if r.get("status") == "ok"]
    faulty = [(r, cases[r["name"]]) for r in ok if cases[r["name"]].target is not None]
    free = {i for i, r in enumerate(ok) if cases[r["name"]].target is None}
    card: dict[str, Any] = {
        "runs": len(rows),
        "ok": len(ok),
        "not_ok": len(rows) - len(ok),
        "faulty_runs": len(faulty),
        "fault_free_runs": len(free),
        "false_alarms": _false_alarms(ok, free),
    }
    card["detection"] = _detection_table(faulty)
    card["isolation"] = _isolation(faulty)
    negatives = [_score(ok[i].get("fault_free_peak_score")) for i in sorted(free)]
    card["threshold_free"] = _areas(faulty, negatives)
    card["min_detectable"] = _min_detectable(faulty, card["false_alarms"]["all_runs"]["per_hour"])
    return card


def _detection_table(faulty: list[tuple[dict[str, Any], Case]]) -> dict[str, Any]:
    """Per class and magnitude bin (multiplier of the floor): runs, detection rate and
    delay (median, p95) [s]."""
    groups: dict[str, dict[str, list[dict[str, Any]]]] = defaultdict(lambda: defaultdict(list))
    for row, case in faulty:
        bin_ = "-" if case.multiplier is None else f"x{case.multiplier:g}"
        groups[case.fault_class][bin_].append(row)
    out: dict[str, Any] = {}
    for cls, bins in groups.items():
        out[cls] = {}
        for bin_, rs in bins.items():
            hits = [r for r in rs if r.get("fault0.detected")]
            delays = [float(r["fault0.detection_delay"]) for r in hits]
            out[cls][bin_] = {"runs": len(rs), "detection_rate": len(hits) / len(rs),
                              **_delays(delays)}  # fmt: skip
    return out


def _isolation(faulty: list[tuple[dict[str, Any], Case]]) -> dict[str, Any]:
    """Isolation accuracy (share of faulty runs isolated as their own target and joint;
    and of the detected ones) and the confusion matrix, true down, isolated across."""
    confusion: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    correct = detected = 0
    for row, case in faulty:
        target = row.get("fault0.isolated_as.target")
        isolated = "none" if target is None else f"{target}/{row.get('fault0.isolated_as.joint')}"
        confusion[_truth(case)][isolated] += 1
        correct += bool(row.get("fault0.isolation_correct"))
        detected += bool(row.get("fault0.detected"))
    n = len(faulty)
    return {
        "accuracy": correct / n if n else None,
        "accuracy_of_detected": correct / detected if detected else None,
        "confusion": {k: dict(sorted(v.items())) for k, v in sorted(confusion.items())},
    }


def _areas(faulty: list[tuple[dict[str, Any], Case]], negatives: list[float]) -> dict[str, Any]:
    """Detection AUROC and AUPRC per class and over every fault, per run: a faulty
    run's detection score (every residual, from its onset) against the fault-free
    runs' (every residual, from their drawn onset: windows of the same length;
    anat_mj/record/scores.py)."""
    by_class: dict[str, list[float]] = defaultdict(list)
    for row, case in faulty:
        by_class[case.fault_class].append(_score(row.get("fault0.detection_score")))
    every = [s for scores in by_class.values() for s in scores]
    out = {
        "unit": "per run",
        "score": "detection_score: every residual, from the onset (the drawn onset in a "
        "fault-free run)",
        "negatives": len(negatives),
        "all": {
            "runs": len(every),
            "auroc": auroc(every, negatives),
            "auprc": auprc(every, negatives),
        },
        "per_class": {
            cls: {"runs": len(s), "auroc": auroc(s, negatives), "auprc": auprc(s, negatives)}
            for cls, s in by_class.items()
        },
    }
    return out


def _min_detectable(
    faulty: list[tuple[dict[str, Any], Case]], false_alarms_per_hour: float | None
) -> dict[str, Any]:
    """Per class and joint: the smallest magnitude detected in >= 95 % of its runs
    (every profile and seed), where the detector raises <= 1 false alarm per hour."""
    runs: dict[str, dict[str, dict[float, list[bool]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(list))
    )
    for row, case in faulty:
        if case.magnitude is not None:
            joint = case.joint or "tool"
            runs[case.fault_class][joint][case.magnitude].append(bool(row.get("fault0.detected")))
    quiet = false_alarms_per_hour is not None and false_alarms_per_hour <= MAX_FALSE_ALARMS_PER_HOUR
    out: dict[str, Any] = {
        "rule": f"detected in >= {MIN_DETECTION_RATE:.0%} of runs, <= "
        f"{MAX_FALSE_ALARMS_PER_HOUR:g} false alarm per hour",
        "false_alarm_rule_met": quiet,
        "per_class": {},
    }
    for cls, joints in runs.items():
        out["per_class"][cls] = {}
        for joint, by_mag in joints.items():
            found = next(
                (m for m in sorted(by_mag) if np.mean(by_mag[m]) >= MIN_DETECTION_RATE), None
            )
            out["per_class"][cls][joint] = found if quiet else None
    return out
