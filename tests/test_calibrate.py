"""Threshold calibration from fault-free seeded runs, end to end on MuJoCo."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from anat_mj.analysis.calibrate import calibrate, fault_free_variant
from anat_mj.cli.main import main
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import load_scenario, parse_scenario

SCENARIO = {
    "name": "cal",
    "robot": {"model": "anat5"},
    "duration": 1.5,
    "reference": {"type": "sine", "amplitude": {"q2": 0.2, "q3": 0.2}, "frequency": 0.3},
    "faults": [
        {
            "id": "b",
            "target": "sensor",
            "joint": "q3",
            "type": "bias",
            "magnitude": 0.05,
            "onset": 1.0,
        }
    ],
    "fdi": {
        "observer": {"type": "stw_tosmo"},
        "detector": {"type": "threshold", "calibration": "cal.calibration.json", "startup": 0.3},
    },
    "controller": {"type": "pd", "kp": [2000, 5.8, 5.8, 5.8, 5.8], "kd": [400, 4.2, 4.2, 4.2, 4.2]},
}


def test_calibrated_thresholds_are_the_fault_free_quantile(tmp_path):
    path = tmp_path / "cal.yaml"
    path.write_text(yaml.safe_dump(SCENARIO))
    out = calibrate(path, runs=2, seed0=7, target_false_alarm_rate=1e-3, margin=1.0, jobs=1)
    doc = json.loads(out.read_text())
    assert out == tmp_path / "cal.calibration.json"
    assert doc["fingerprint"]["inputs"]["fdi"]["detector"] == {"type": "threshold", "startup": 0.3}
    assert doc["provenance"]["seeds"] == [7, 8]
    # Recompute the quantile from the same fault-free runs.
    variant = parse_scenario(fault_free_variant(SCENARIO, "x"), "x")
    pooled = []
    for seed in (7, 8):
        c = run_scenario(variant, seed=seed).columns
        keep = c["t"] >= 0.3
        pooled.append(
            np.stack([c[f"residual.{n}"][keep] for n in sorted(doc["thresholds"])], axis=1)
        )
    expected = np.quantile(np.concatenate(pooled), 1 - 1e-3, axis=0, method="higher")
    np.testing.assert_allclose(
        [doc["thresholds"][n] for n in sorted(doc["thresholds"])], expected, rtol=0, atol=0
    )
    # The scenario now loads its calibration (relative to the file) and detects its fault.
    result = run_scenario(load_scenario(path))
    metrics = result.summary["metrics"]["b"]
    assert metrics["detected"] and metrics["isolation_correct"], result.summary["metrics"]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["sensor_bias", "actuator_loss"])
def test_checked_in_example_calibrations_equal_their_recipe(tmp_path, name):
    """The examples' committed thresholds are what `anat-mj calibrate` (the command in
    the scenario's comment) gives with today's code: a change of the loop that moves the
    fault-free residuals must come with regenerated files, as the models do. (The
    thesis files take 20 runs of 40 s each: `anat-mj calibrate` them after such a change.)"""
    examples = Path(__file__).resolve().parent.parent / "scenarios" / "examples"
    shutil.copy(examples / f"{name}.yaml", tmp_path)
    assert main(["calibrate", str(tmp_path / f"{name}.yaml"), "-j", "2"]) == 0
    made = json.loads((tmp_path / f"{name}.calibration.json").read_text())
    committed = json.loads((examples / f"{name}.calibration.json").read_text())
    assert made["thresholds"].keys() == committed["thresholds"].keys()
    # Bit-equal on this machine; 1e-3 leaves room for another CPU's math paths moving
    # last bits that a 10 s sliding-mode loop can amplify, and still catches a stale
    # file (the sensor_bias one had drifted by 7%).
    for key, value in committed["thresholds"].items():
        assert made["thresholds"][key] == pytest.approx(value, rel=1e-3), key
    assert made["provenance"]["seeds"] == committed["provenance"]["seeds"]
    assert made["fingerprint"] == committed["fingerprint"]


def test_committed_calibrations_fit_every_scenario_that_names_them():
    """Each example, thesis, task and tolerance scenario loads its calibration with no stale refusal
    and no warning: the files carry the fingerprint of the scenario that uses them."""
    import warnings

    root = Path(__file__).resolve().parent.parent / "scenarios"
    folders = ("examples", "thesis", "task", "tolerance")
    paths = sorted(p for folder in folders for p in root.glob(f"{folder}/*.yaml"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        named = [p for p in paths if load_scenario(p).fdi is not None]
    assert len(named) > 10
