"""Task-space references in the closed loop (issue 13, phase 2), on MuJoCo runs: the
tool follows the path, a braked joint stays put, the supervisor tells a total actuator
failure from a partial one, and bad ``tool_path`` / ``ik`` / ``scene`` keys are refused
naming the file and the key path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

import anat_mj
from anat_mj.errors import ScenarioError
from anat_mj.task.metrics import waypoint_errors
from anat_mj.task.path import ToolPath

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "scenarios" / "task"
#: The first two of the ten cycles (3.6 s each) after the 2 s approach.
SHORT = {"duration": 9.3}


def _run(name: str, overrides: dict | None = None, **more):
    return anat_mj.run(TASK / f"{name}.yaml", overrides={**(overrides or {}), **more})


def _tool(columns, prefix: str = "tool") -> np.ndarray:
    return np.stack([columns[f"{prefix}.{a}"] for a in "xyz"], axis=1)


def test_fault_free_tool_follows_the_waypoints():
    r = _run("triangle_fault_free", SHORT)
    task = r.summary.task
    assert r.summary.status == "ok"
    # bounds: 1 mm RMSE along the path, every waypoint visit within 1.5 mm
    assert task["tool_rmse"] < 1e-3
    ref = yaml.safe_load((TASK / "triangle_fault_free.yaml").read_text())["reference"]
    path = ToolPath(np.array(ref["waypoints"]), ref["speed"], 2)  # the cycles run here
    t = r.columns["t"] - ref["start"]
    on = t >= 0
    errors = waypoint_errors(t[on], _tool(r.columns)[on], path)
    assert errors.max() < 1.5e-3
    # tool_ref is the path itself after start
    full = ToolPath(np.array(ref["waypoints"]), ref["speed"], ref["cycles"])
    assert np.allclose(_tool(r.columns, "tool_ref")[on], full.positions(t[on]))


def test_the_braked_joint_does_not_move_and_the_task_goes_on():
    r = _run("triangle_float_q3", duration=19.0)
    brakes = r.summary.to_dict()["brakes"]
    assert [b["joint"] for b in brakes] == ["q3"]
    assert brakes[0]["time"] > 16.7  # after the onset, never before
    c = r.columns
    after = c["t"] >= brakes[0]["time"] + 0.01  # the brake's impact settles in ~10 ms
    q3 = c["q.q3"][after]
    assert np.abs(q3 - brakes[0]["held"]).max() < 2e-3  # rad
    assert np.ptp(c["qref.q3"][after]) == 0.0  # frozen in the IK
    assert r.summary.task["tool_rmse_post_fault"] < 5e-3
    none = _run("triangle_float_q3", duration=19.0, supervisor={"response": "none"})
    assert none.summary.to_dict()["brakes"] == []
    assert np.ptp(none.columns["q.q3"][after]) > 0.1  # the floating joint wanders


def test_an_unreachable_task_is_reported():
    # q2 braked near 0.65 rad: the triangle leaves the reachable set (docs/task.md)
    r = _run("triangle_float_q2", {"faults[0].onset": 15.0, "duration": 22.0})
    assert r.summary.task["braked"] == ["q2"]
    assert not r.summary.task["reachable"] and r.summary.task["ik_max_error"] > 5e-3
    ok = _run("triangle_float_q2", duration=22.0)
    assert ok.summary.task["reachable"] and ok.summary.task["ik_max_error"] < 1e-3


@pytest.mark.parametrize(
    ("fault", "braked"),
    [
        ({"type": "stuck"}, True),
        ({"type": "bias", "magnitude": 0.3}, False),
        ({"type": "loss_of_effectiveness", "magnitude": 0.5}, False),
    ],
)
def test_total_failure_rule(fault, braked):
    spec = {"id": "f", "target": "actuator", "joint": "q4", "onset": 16.7, **fault}
    r = _run("triangle_float_q4", duration=18.0, faults=[spec])
    identified = [e.get("identified") for e in r.summary.responses if e["joint"] == "q4"]
    assert ("total" in identified) is braked
    assert bool(r.summary.task["braked"]) is braked


def test_task_runs_are_deterministic():
    a = _run("triangle_stuck_q2", duration=17.5)
    b = _run("triangle_stuck_q2", duration=17.5)
    assert a.columns.keys() == b.columns.keys()
    for name in a.columns:
        assert np.array_equal(a.columns[name], b.columns[name]), name


def _bad(tmp_path: Path, change, expected: str) -> None:
    data = yaml.safe_load((TASK / "triangle_fault_free.yaml").read_text())
    data["fdi"]["detector"]["calibration"] = str(TASK / "triangle_fault_free.calibration.json")
    change(data)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError) as err:
        anat_mj.load(path)
    message = str(err.value)
    assert str(path) in message and expected in message, message


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda d: d["reference"].update(waypoints=[[0.3, 0.0]]), "reference.waypoints[0]"),
        (lambda d: d["reference"].update(speed=0), "reference.speed"),
        (lambda d: d["reference"].update(speedd=1), "reference.speedd"),
        (
            lambda d: d["reference"].update(waypoints=[[0.3, 0, 0.9]] * 2),
            "reference: waypoints: segment 0 -> 1 has zero length",
        ),
        (lambda d: d.update(ik={"solver": "qp"}), "ik.solver"),
        (lambda d: d.update(ik={"rate": 300}), "ik.rate: expected a rate that divides"),
        (lambda d: d.update(ik={"rate": 20, "gain": 50}), "ik: gain: expected gain / rate"),
        (lambda d: d.update(ik={"posture": {"q9": 0.0}}), "ik.posture: unknown joint"),
        (lambda d: d.update(ik={"options": {"dampng": 0.1}}), "ik.options: expected keyword"),
        (
            lambda d: d.update(scene={"obstacles": [{"type": "sphere", "center": [0, 0, 1]}]}),
            "scene.obstacles[0].radius",
        ),
        (
            lambda d: d.update(scene={"obstacles": [{"type": "cone", "center": [0, 0, 1]}]}),
            "scene.obstacles[0]",
        ),
        (
            lambda d: d.update(reference={"type": "hold"}, ik={"rate": 100}),
            "ik: expected only with reference.type tool_path",
        ),
    ],
)
def test_bad_task_keys_name_the_file_and_key(tmp_path, change, expected):
    _bad(tmp_path, change, expected)


def test_recording_shows_path_trace_obstacle_and_brake(tmp_path):
    from rerun.chunk import RrdReader

    from anat_mj.record.rerun_events import BRAKED_RGBA

    r = _run("triangle_float_q3", duration=17.5)
    rrd = r.save(tmp_path / "run", record=True) / "run.rrd"
    chunks: dict[str, list] = {}
    for chunk in RrdReader(rrd).stream().to_chunks():
        chunks.setdefault(chunk.entity_path, []).append(chunk)
    for path in ("/world/task/reference", "/world/task/trace", "/world/task/tool"):
        assert path in chunks, path
    text = [
        row
        for c in chunks["/events/brakes"]
        for row in c.to_record_batch().column("TextLog:text").to_pylist()
    ]
    assert "brake on q3" in text[0][0]
    colours = [
        row
        for c in chunks["/world/base/link1/link2/link3/visual/link3_plate_top"]
        if not c.is_static
        for row in c.to_record_batch().column("Boxes3D:colors").to_pylist()
    ]
    packed = int.from_bytes(bytes(BRAKED_RGBA.tolist()), "big")
    assert packed in {v for row in colours for v in row}
    obstacle = _run("triangle_obstacle", duration=2.1)
    rrd = obstacle.save(tmp_path / "obstacle", record=True) / "run.rrd"
    paths = {c.entity_path for c in RrdReader(rrd).stream().to_chunks()}
    assert "/world/group1/obstacle_post" in paths
