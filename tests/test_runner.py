"""The closed-loop runner on MuJoCo: contract files, determinism, divergence and
information separation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import stage_spies
from conftest import REPO

from anat_mj.cli.main import main
from anat_mj.config.limits import Checks
from anat_mj.loop.runner import run_scenario, run_to_directory
from anat_mj.loop.validate import load_scenario, parse_scenario
from anat_mj.model import build
from anat_mj.record.columns import JOINT_SIGNALS

EXAMPLES = sorted((REPO / "scenarios" / "examples").glob("*.yaml"))
FAULT_FREE = REPO / "scenarios" / "examples" / "fault_free.yaml"
SENSOR_BIAS = REPO / "scenarios" / "examples" / "sensor_bias.yaml"
SUMMARY_KEYS = {
    "scenario",
    "seed",
    "status",
    "sim_time",
    "steps",
    "wall_time",
    "realtime_factor",
    "faults",
    "detections",
    "metrics",
    "recovery_band",
    "false_alarms",
    "tracking_rmse",
    "chattering",
}
WALL_FIELDS = {"wall_time", "realtime_factor"}


def parse_scenario_here(data: dict, source: str, checks=None):
    """Parse an example's mapping with its relative files resolved as load_scenario does."""
    return parse_scenario(data, source, base_dir=REPO / "scenarios" / "examples", checks=checks)


def short(path: Path, duration: float = 1.0, **extra) -> dict:
    import yaml

    data = yaml.safe_load(path.read_text())
    data["duration"] = duration
    for fault in data.get("faults", []):
        fault["onset"] = min(fault["onset"], duration / 2)
    data.update(extra)
    return data


@pytest.mark.parametrize("example", EXAMPLES, ids=lambda p: p.stem)
def test_examples_write_the_contract_files(tmp_path, example):
    out = tmp_path / example.stem
    code = main(["run", str(example), "--out", str(out), "--no-rerun"])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary) >= SUMMARY_KEYS
    assert summary["status"] == "ok"
    table = pq.read_table(out / "timeseries.parquet")
    scenario = load_scenario(example)
    assert table.num_rows == scenario.steps == summary["steps"]
    joints = summary["joints"]
    expected = {"t"} | {f"{s}.{j}" for s in JOINT_SIGNALS for j in joints}
    expected |= {f"fault.{f['id']}" for f in summary["faults"]}
    assert expected <= set(table.column_names)
    for fault in summary["faults"]:
        assert set(summary["metrics"][fault["id"]]) == {
            "detected",
            "detection_delay",
            "isolated_as",
            "isolation_correct",
            "isolation_delay",
            "residuals_fired",
            "peak_score",  # anat_mj/record/scores.py
            "detection_score",
            # fault tolerance (anat_mj/record/recovery.py)
            "peak_deviation",
            "tool_peak_deviation",
            "recovery_time",
            "recovery_status",
            "rmse_after_recovery",
            "control_effort",
        }
        assert set(summary["metrics"][fault["id"]]["peak_deviation"]) == set(joints)
    band = summary["recovery_band"]
    if not summary["faults"]:
        assert band["source"] == "fault_free"
    else:  # the pre-fault window [settling_time, first onset) may be empty (cascade.yaml)
        assert band["source"] == ("pre_fault" if band["stop"] > band["start"] else None)
    assert set(summary["tracking_rmse"]) == set(joints)


def test_same_seed_same_bytes(tmp_path):
    scenario = parse_scenario_here(short(SENSOR_BIAS, 0.5), "s.yaml")  # with FDI
    a = run_to_directory(scenario, tmp_path / "a", rerun=False)
    b = run_to_directory(scenario, tmp_path / "b", rerun=False)
    assert (tmp_path / "a/timeseries.parquet").read_bytes() == (
        tmp_path / "b/timeseries.parquet"
    ).read_bytes()
    strip = lambda s: {k: v for k, v in s.items() if k not in WALL_FIELDS}  # noqa: E731
    assert strip(a.summary) == strip(b.summary)
    c = run_scenario(scenario, seed=scenario.seed + 1)
    assert not np.array_equal(c.columns["y.q2"], a.columns["y.q2"])


def test_loss_of_effectiveness_halves_the_applied_torque():
    data = short(REPO / "scenarios/examples/actuator_loss.yaml", 1.0)
    result = run_scenario(parse_scenario_here(data, "s.yaml"))
    t, cmd, act = (result.columns[k] for k in ("t", "tau_cmd.q2", "tau_act.q2"))
    onset = result.summary["faults"][0]["onset"]
    after, before = t >= onset, t < onset
    np.testing.assert_allclose(act[after], 0.5 * cmd[after], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(act[before], cmd[before], rtol=1e-12, atol=1e-12)


def test_sensor_bias_shifts_the_reading_not_the_joint():
    data = short(
        REPO / "scenarios/examples/sensor_bias.yaml",
        1.0,
        sensors={"noise_std": 0.0, "resolution": 0.0},
    )
    # a noise-free encoder makes the example's calibration stale; this test is about the
    # reading, not about detection, so the stale thresholds are let through
    ignore_stale = Checks(stale_calibration="ignore")
    result = run_scenario(parse_scenario_here(data, "s.yaml", ignore_stale))
    c = result.columns
    after = c["t"] >= result.summary["faults"][0]["onset"]
    np.testing.assert_allclose((c["y.q3"] - c["q.q3"])[after], 0.05, atol=1e-12)
    np.testing.assert_allclose((c["y.q3"] - c["q.q3"])[~after], 0.0, atol=1e-12)


def test_divergence_gives_status_exit_3_and_partial_files(tmp_path):
    import yaml

    data = short(FAULT_FREE, 1.0, controller={"type": "stage_spies:NanController"})
    path = tmp_path / "unstable.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--no-rerun"]) == 3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "diverged"
    assert 0.1 <= summary["diverged_at"] < 0.2
    rows = pq.read_table(out / "timeseries.parquet").num_rows
    assert 100 < rows <= 110, rows
    assert rows == summary["steps"]


def test_stages_cannot_reach_the_plant(monkeypatch):
    from anat_mj.plant import plant as plant_module

    plants: list[object] = []
    original_init = plant_module.Plant.__init__

    def spy_init(self, *args, **kwargs):
        original_init(self, *args, **kwargs)
        plants.append(self)

    monkeypatch.setattr(plant_module.Plant, "__init__", spy_init)
    stage_spies.SEEN.clear()
    data = short(
        SENSOR_BIAS,
        0.05,
        controller={"type": "stage_spies:SpyController"},
        fdi={
            "observer": {"type": "stage_spies:SpyObserver"},
            "detector": {"type": "threshold", "threshold": 0.01},
        },
    )
    run_scenario(parse_scenario_here(data, "s.yaml"))
    plant = plants[-1]
    owned = [o for o in _walk(plant) if type(o).__name__ in ("MjData", "MjModel")]
    assert owned, "the plant owns an MjModel and an MjData"
    plant_objects = {id(o) for o in owned} | {id(plant)}
    assert len(stage_spies.SEEN) >= 4  # the observer and the controller both looked
    for seen in stage_spies.SEEN:
        assert not (seen & plant_objects), "a stage can reach the plant's model or data"


def _walk(root: object) -> list[object]:
    import gc

    out, stack, seen = [], [root], set()
    while stack:
        obj = stack.pop()
        if id(obj) in seen or isinstance(obj, type):
            continue
        seen.add(id(obj))
        out.append(obj)
        if type(obj).__module__.startswith(("anat_mj", "builtins", "mujoco")):
            stack.extend(gc.get_referents(obj))
    return out


def test_nominal_model_is_mismatched_and_separate():
    from anat_mj.loop.lockstep import Lockstep

    scenario = parse_scenario_here(short(FAULT_FREE, 0.1), "s.yaml")
    loop = Lockstep([scenario], [5]).worlds[0]
    truth = build(4, True, False)
    assert loop.nominal.model is not loop.model
    moving = truth.body_dofnum > 0
    ratio = loop.nominal.model.body_mass[moving] / truth.body_mass[moving]
    assert np.all(np.abs(ratio - 1) <= 0.05) and np.any(np.abs(ratio - 1) > 1e-3)
