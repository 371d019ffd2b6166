"""The learned detector (anat_mj/observers/learned.py, anat_mj/bench/train.py): its
features, its inference against a hand computation on MuJoCo data, and training on a
suite's train split."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

import anat_mj
from anat_mj.bench.suite import content_hash, load_suite, split_of_seed
from anat_mj.bench.train import train
from anat_mj.errors import ScenarioError
from anat_mj.observers.learned import FAST, FEATURES, FORMAT, SLOW, FeatureState

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "thesis" / "ch3_momentum_actuator_q3.yaml"


def test_the_features_follow_their_moving_averages():
    dt, k = 1e-3, 50
    state = FeatureState((2,), dt)
    for _ in range(k):
        phi = state.step(np.array([2.0, -1.0]))
    fast = 1 - math.exp(-k * dt / FAST)  # an EMA of a step after k ticks
    slow = 1 - math.exp(-k * dt / SLOW)
    np.testing.assert_allclose(phi[:, 0], [2.0 * fast, -1.0 * fast], rtol=1e-12)
    np.testing.assert_allclose(phi[:, 1], [2.0 * fast, 1.0 * fast], rtol=1e-12)
    np.testing.assert_allclose(phi[:, 2], [2.0 * slow, 1.0 * slow], rtol=1e-12)
    # EMA(r²) − EMA(r)² of a step from zero: fast (1 − fast) r²
    np.testing.assert_allclose(phi[:, 3], [4.0 * fast * (1 - fast), fast * (1 - fast)],
                               rtol=1e-9)  # fmt: skip


def weights_file(path: Path, n: int = 5) -> Path:
    rng = np.random.default_rng(3)
    data = {
        "format": FORMAT, "features": list(FEATURES), "momentum": {"gain": 10.0},
        "mean": rng.normal(size=(n, 4)).tolist(), "scale": (1 + rng.random((n, 4))).tolist(),
        "weights": rng.normal(size=(n, 4)).tolist(), "bias": rng.normal(size=n).tolist(),
        "provenance": {"seeds": [2**20 + 1]},
    }  # fmt: skip
    path.write_text(json.dumps(data))
    return path


def test_the_residual_is_the_logistic_model_of_the_momentum_features(tmp_path):
    """On a MuJoCo run, learned.tau<j> equals σ(w·(φ − mean)/scale + b) computed here from
    the recorded f̂ (the momentum residual) with the same recursion."""
    model = weights_file(tmp_path / "w.json")
    fdi = {"observer": {"type": "learned", "model": str(model)},
           "detector": {"type": "threshold", "threshold": 2.0}}  # fmt: skip
    run = anat_mj.run(SCENARIO, overrides={"duration": 4.0, "faults[0].onset": 2.0, "fdi": fdi})
    c, joints = run.columns, run.summary["joints"]
    data = json.loads(model.read_text())
    r = np.stack([c[f"fhat.{j}"] for j in joints], axis=1)
    state = FeatureState((5,), 1e-3)
    phi = np.stack([state.step(row).copy() for row in r])
    z = ((phi - data["mean"]) / data["scale"] * data["weights"]).sum(axis=-1) + data["bias"]
    expected = 1 / (1 + np.exp(-z))
    got = np.stack([c[f"residual.learned.tau{j + 1}"] for j in range(5)], axis=1)
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_a_bad_weights_file_is_refused_with_the_key(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "something else"}))
    fdi = {"observer": {"type": "learned", "model": str(bad)},
           "detector": {"type": "threshold", "threshold": 2.0}}  # fmt: skip
    with pytest.raises(ScenarioError, match=r"fdi.observer.model: .*expected a anat-mj-learned"):
        anat_mj.run(SCENARIO, overrides={"duration": 4.0, "fdi": fdi})


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """Trained on a small suite's train split: 4 s runs, actuator biases on q2 and q3
    at 1 and 10 floors, and as many fault-free runs."""
    tmp = tmp_path_factory.mktemp("learn")
    data = yaml.safe_load((ROOT / "suites" / "fdi-anat5-v1.yaml").read_text())
    data.update(
        suite="tinylearn",
        onsets=[2.0],
        multipliers=[1, 10],
        joints=["q2", "q3"],
        profiles={"abrupt": {}},
        fault_free=1.0,
        calibration_runs=2,
        calibration_rate=1.0e-3,
        splits={"train": 2, "validation": 1, "test": 1},
    )
    data["base"]["duration"] = 4.0
    data["classes"] = {"actuator.bias": data["classes"]["actuator.bias"]}
    data["content_hash"] = content_hash(data)
    (tmp / "suite.yaml").write_text(yaml.safe_dump(data))
    suite = load_suite(tmp / "suite.yaml")
    out = tmp / "learned.json"
    return suite, out, train(suite, out, jobs=2, every=5)  # fmt: skip


def test_training_reads_only_train_seeds_and_records_them(trained):
    suite, _, data = trained
    seeds = data["provenance"]["seeds"]
    assert len(seeds) == 16  # 4 fault cases + 4 fault-free, 2 seeds each
    assert all(split_of_seed(s) == "train" for s in seeds)
    assert set(seeds) == {seed for _, seed, _ in suite.runs("train")}


def test_the_trained_detector_sees_the_fault_on_its_joint(trained):
    _, model, _ = trained
    fdi = {"observer": {"type": "learned", "model": str(model)},
           "detector": {"type": "threshold", "threshold": 2.0}}  # fmt: skip
    run = anat_mj.run(SCENARIO, overrides={"duration": 4.0, "faults[0].onset": 2.0, "fdi": fdi},
                      seed=12345)  # a seed of no split  # fmt: skip
    c, t = run.columns, run.columns["t"]
    p3 = c["residual.learned.tau3"]
    before, after = (t > 1.0) & (t < 2.0), t > 2.3
    assert p3[after].mean() > 0.9 > 0.1 > p3[before].mean()
