"""Train the learned detector (anat_mj/observers/learned.py) on a suite's **train**
split, and write its weights file (docs/benchmark.md, "The learned detector").

    python -m anat_mj.bench.train fdi-anat5-v1 --out suites/methods/learned.model.json [-j 2]

The train split's actuator and friction cases and its fault-free cases are run with
the generalized-momentum observer (the learned detector's input); each run's residual
goes through the same feature recursion the detector runs online; one tick in
``--every`` is kept; and per joint a logistic regression (scikit-learn, balanced class
weights) learns p(an actuator or friction fault on this joint is active | features).
The file records the seeds it read (all train seeds: ``tests/test_bench.py`` checks).
scikit-learn is needed here only (the ``learn`` extra), never at run time.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.bench.suite import Suite, load_suite, resolve_suite, split_of_seed
from anat_mj.observers.learned import FEATURES, FORMAT, FeatureState

__all__ = ["MOMENTUM", "main", "run_features", "train"]

#: The momentum observer the learned detector reads (its default tuning).
MOMENTUM: dict[str, Any] = {"gain": 10.0}
#: A threshold no residual reaches: the training runs raise no alarm.
_NEVER = 1e30


def _scenario(suite: Suite, fault: dict[str, Any] | None) -> dict[str, Any]:
    data = copy.deepcopy(suite.base)
    data.update(
        name=f"{suite.label}-train",
        faults=[fault] if fault else [],
        fdi={"observer": {"type": "momentum", **MOMENTUM},
             "detector": {"type": "threshold", "threshold": _NEVER}},
    )  # fmt: skip
    return data


def run_features(task: tuple[dict[str, Any], int, str | None, int]) -> tuple[np.ndarray, ...]:
    """One training run: its features (m, n, 4) and labels (m, n) on every ``every``-th
    tick (worker process)."""
    from anat_mj.loop.runner import run_scenario
    from anat_mj.loop.validate import parse_scenario

    data, seed, joint, every = task
    result = run_scenario(parse_scenario(data, "<train>"), seed=seed)
    c = result.columns
    joints = result.summary["joints"]
    r = np.stack([c[f"fhat.{j}"] for j in joints], axis=1)
    state = FeatureState((len(joints),), float(c["t"][1] - c["t"][0]))
    phi = np.stack([state.step(row).copy() for row in r])
    active = np.asarray(c.get("fault.fault", np.zeros(len(r)))) > 0
    labels = np.zeros(r.shape, bool)
    if joint is not None:
        labels[:, joints.index(joint)] = active
    keep = slice(every, None, every)  # the first tick carries the observer's start
    return phi[keep], labels[keep]


def train(suite: Suite, out: Path, jobs: int | None = None, every: int = 10) -> dict[str, Any]:
    """Fit and write the weights; the written mapping."""
    from sklearn.linear_model import LogisticRegression

    tasks, seeds = [], []
    for case, seed, onset in suite.runs("train"):
        wanted = case.target is None or (
            case.target in ("actuator", "component")
            and case.type in ("bias", "loss_of_effectiveness", "stuck", "float", "friction")
        )
        if not wanted:
            continue
        assert split_of_seed(seed) == "train"
        tasks.append((_scenario(suite, case.fault(onset)), seed, case.joint, every))
        seeds.append(seed)
    with ProcessPoolExecutor(max_workers=jobs or os.cpu_count() or 1) as pool:
        parts = list(pool.map(run_features, tasks))
    phi = np.concatenate([p for p, _ in parts])
    labels = np.concatenate([lab for _, lab in parts])
    n = phi.shape[1]
    mean = phi.mean(axis=0)
    scale = phi.std(axis=0) + 1e-12
    # a joint without a fault in the training set says "no fault" (p = σ(−20) ≈ 2e-9)
    weights, bias = np.zeros((n, len(FEATURES))), np.full(n, -20.0)
    for j in range(n):
        if not labels[:, j].any():
            continue
        x = (phi[:, j, :] - mean[j]) / scale[j]
        fit = LogisticRegression(class_weight="balanced", max_iter=1000).fit(x, labels[:, j])
        weights[j], bias[j] = fit.coef_[0], fit.intercept_[0]
    data = {
        "format": FORMAT,
        "features": list(FEATURES),
        "momentum": MOMENTUM,
        "mean": mean.tolist(),
        "scale": scale.tolist(),
        "weights": weights.tolist(),
        "bias": bias.tolist(),
        "provenance": {
            "suite": suite.label,
            "content_hash": suite.content_hash,
            "split": "train",
            "runs": len(tasks),
            "ticks": int(phi.shape[0]),
            "positive_ticks": labels.sum(axis=0).tolist(),
            "every": every,
            "seeds": seeds,
        },
    }
    out.write_text(json.dumps(data, indent=1) + "\n")
    return data


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("suite", help="suite file or name")
    parser.add_argument("--out", type=Path, required=True, help="weights file (JSON)")
    parser.add_argument("-j", "--jobs", type=int)
    parser.add_argument("--every", type=int, default=10, help="keep one tick in N (10)")
    args = parser.parse_args(argv)
    data = train(load_suite(resolve_suite(args.suite)), args.out, args.jobs, args.every)
    prov = data["provenance"]
    print(f"{args.out}: {prov['runs']} train runs, {prov['ticks']} ticks")


if __name__ == "__main__":
    main()
