"""Scenario validation at the boundary: every bad input gives exit 2, a message
naming the file and key path, and no run directory."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from anat_mj.cli.main import main
from anat_mj.errors import ScenarioError
from anat_mj.loop.validate import load_scenario, parse_scenario

BASE = {
    "name": "t",
    "robot": {"model": "anat5"},
    "duration": 1.0,
    "faults": [
        {
            "id": "b",
            "target": "sensor",
            "joint": "q3",
            "type": "bias",
            "magnitude": 0.01,
            "onset": 0.5,
        }
    ],
}


def _with(path: str, value, base=BASE):
    data = yaml.safe_load(yaml.safe_dump(base))
    keys = path.replace("]", "").replace("[", ".").split(".")
    node = data
    for key in keys[:-1]:
        node = node[int(key)] if key.isdigit() else node.setdefault(key, {})
    last = keys[-1]
    if last.isdigit():
        node[int(last)] = value
    else:
        node[last] = value
    return data


BAD = {
    "wrong type": (_with("duration", "long"), "duration"),
    "unknown key": (_with("durration", 3.0), "durration"),
    "nan": (_with("duration", float("nan")), "duration"),
    "negative timestep": (_with("timestep", -0.001), "timestep"),
    "unknown joint in fault": (_with("faults[0].joint", "q9"), "faults[0].joint"),
    "onset after duration": (_with("faults[0].onset", 2.0), "faults[0].onset"),
    "onset after end": (_with("faults[0].end", 0.2), "faults[0]"),
    "unknown fault type": (_with("faults[0].type", "melted"), "faults[0]"),
    "loe out of range": (
        _with(
            "faults[0]",
            {
                "target": "actuator",
                "joint": "q2",
                "type": "loss_of_effectiveness",
                "magnitude": 1.5,
                "onset": 0.1,
            },
        ),
        "faults[0]",
    ),
    "reference outside limits": (
        _with("reference", {"type": "hold", "q": {"q2": 2.0}}),
        "reference",
    ),
    "sine outside limits": (
        _with("reference", {"type": "sine", "amplitude": {"q1": 0.5}, "frequency": 1}),
        "reference",
    ),
    "unknown reference type": (_with("reference", {"type": "spiral"}), "reference"),
    "reference unknown joint": (
        _with("reference", {"type": "hold", "q": {"q8": 0.1}}),
        "reference",
    ),
    "unknown controller": (_with("controller", {"type": "lqr"}), "controller.type"),
    "bad module:Class": (_with("controller", {"type": "nonexistent_pkg:Ctl"}), "controller.type"),
    "not a controller class": (
        _with("controller", {"type": "collections:OrderedDict"}),
        "controller.type",
    ),
    "bad controller param": (_with("controller", {"type": "pd", "kq": 3}), "controller"),
    "negative gain": (_with("controller", {"type": "pd", "kp": -1}), "controller"),
    "initial outside limits": (_with("initial", {"q": {"q1": 0.1}}), "initial.q.q1"),
    # MuJoCo would flag it diverged at t = 0 (exit 3 with no rows): refused up front
    "initial velocity past MuJoCo's bound": (
        _with("initial", {"qd": {"q2": 1.0e11}}),
        "initial.qd.q2: expected |value| < 1e+10",
    ),
    "unknown robot": (_with("robot", {"model": "anat99"}), "robot.model"),
    "missing duration": ({k: v for k, v in BASE.items() if k != "duration"}, "duration"),
    "control period not a multiple": (_with("control_period", 0.0015), "control_period"),
    "negative noise": (_with("sensors", {"noise_std": -1.0}), "sensors.noise_std"),
    "duplicate fault ids": (_with("faults", [BASE["faults"][0], BASE["faults"][0]]), "faults"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scenario_names_the_key_path(case):
    data, key = BAD[case]
    with pytest.raises(ScenarioError) as info:
        parse_scenario(data, "s.yaml")
    message = str(info.value)
    assert message.startswith("s.yaml: "), message
    assert key in message, message


def test_valid_base_parses():
    scenario = parse_scenario(BASE, "s.yaml")
    assert scenario.steps == 1000
    assert scenario.faults[0].joint == "q3"


def test_stage_types_default_as_documented_when_a_mapping_gives_parameters_only():
    """docs/scenarios.md: ``fdi.detector.type`` defaults to threshold, ``controller.type``
    to pd, also when the mapping is given with parameters only."""
    data = _with("controller", {"kp": 8.0})
    data["fdi"] = {"observer": {"type": "stw_tosmo"}, "detector": {"threshold": 0.01}}
    scenario = parse_scenario(data, "s.yaml")
    assert scenario.controller.type == "pd" and scenario.controller.params() == {"kp": 8.0}
    assert scenario.fdi.detector.type == "threshold"
    assert scenario.fdi.detector.params() == {"threshold": 0.01}
    no_detector = _with("fdi", {"observer": {"type": "stw_tosmo"}})
    with pytest.raises(ScenarioError, match=r"fdi\.detector.*'threshold' or 'calibration'"):
        parse_scenario(no_detector, "s.yaml")


def test_default_fault_ids_name_the_joint_or_the_tool():
    faults = [
        {"target": "sensor", "joint": "q3", "type": "bias", "magnitude": 0.01, "onset": 0.5},
        {"target": "component", "type": "payload", "magnitude": 1.0, "onset": 0.5},
    ]
    scenario = parse_scenario({**BASE, "faults": faults}, "s.yaml")
    assert scenario.resolved_fault_ids() == ["f0_sensor_bias_q3", "f1_component_payload_tool"]


@pytest.mark.parametrize(
    "content, expected",
    [
        ("name: [unclosed", "malformed YAML"),
        ("", "empty file"),
        ("- just\n- a list\n", "expected a mapping"),
        ("!!python/object:os.system {}", "malformed YAML"),  # safe_load only
    ],
)
def test_bad_files(tmp_path, content, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(content)
    with pytest.raises(ScenarioError, match=expected) as info:
        load_scenario(path)
    assert str(path) in str(info.value)


def test_directory_instead_of_file(tmp_path):
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


@pytest.mark.parametrize("case", ["unknown key", "onset after duration", "bad module:Class"])
def test_cli_exit_2_and_nothing_written(tmp_path, case, capsys):
    data, key = BAD[case]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "run"
    code = main(["run", str(path), "--out", str(out), "--no-rerun"])
    assert code == 2
    err = capsys.readouterr().err
    assert str(path) in err and key in err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["s.yaml"]


def test_cli_subprocess_exit_code(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: x\nduration: -1\n")
    proc = subprocess.run(
        [sys.executable, "-m", "anat_mj.cli", "run", str(path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert proc.returncode == 2
    assert "duration" in proc.stderr
    assert not (Path(tmp_path) / "runs").exists()
