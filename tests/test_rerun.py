"""run.rrd read back with rerun's own reader, against the columns it was written from."""

from __future__ import annotations

import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from rerun.chunk import RrdReader
from synthetic_run import synthetic_run

from anat_mj.model import build
from anat_mj.record.rerun import RecordingError, write_recording

RERUN = str(Path(sys.executable).with_name("rerun"))


@pytest.fixture(scope="module")
def run():
    return synthetic_run(build(trunk=4, wrist=False), duration=2.0)


@pytest.fixture(scope="module")
def rrd(run, tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("run")
    pq.write_table(pa.table(run.columns), run_dir / "timeseries.parquet")
    return write_recording(run_dir, run.model, run.columns, run.summary, run.scenario_yaml)


@pytest.fixture(scope="module")
def chunks(rrd):
    """Entity path → list of record batches (temporal and static)."""
    by_path = defaultdict(list)
    for chunk in RrdReader(rrd).stream().to_chunks():
        by_path[chunk.entity_path].append(chunk)
    return by_path


def temporal(chunks, path: str, component: str = "Scalars:scalars"):
    """Times [s] and values of one component of an entity, in time order."""
    times, values = [], []
    for c in chunks[path]:
        if c.is_static:
            continue
        rb = c.to_record_batch()
        if component not in rb.schema.names:
            continue
        times.append(rb.column("sim_time").cast(pa.int64()).to_numpy() * 1e-9)
        values += rb.column(component).to_pylist()
    order = np.argsort(np.concatenate(times), kind="stable")
    return np.concatenate(times)[order], [values[i] for i in order]


def test_rrd_verify_passes(rrd):
    out = subprocess.run([RERUN, "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_entity_tree_mirrors_the_mjcf_bodies(chunks):
    for path in [
        "/world/base/link1",
        "/world/base/link1/link2/link3/link4/link5",
        "/world/base/link1/link2/visual/link2_plate_top",
        "/world/base/link1/link2/collision/link2_hull",
        "/world/base/visual/lift_column",
    ]:
        assert path in chunks, sorted(chunks)[:20]


def test_joint_signals_match_the_parquet(chunks, rrd, run):
    table = pq.read_table(rrd.parent / "timeseries.parquet")
    t = table.column("t").to_numpy()
    for j in ("q1", "q3", "q5"):
        times, values = temporal(chunks, f"/joints/{j}/signals")
        values = np.array(values)
        assert values.shape == (len(t), 7)
        np.testing.assert_allclose(times, t, atol=1e-9)
        for k, prefix in enumerate(("q", "y", "qref", "qhat", "tau_cmd", "tau_act", "fhat")):
            np.testing.assert_array_equal(values[:, k], table.column(f"{prefix}.{j}").to_numpy())


def test_residuals_and_thresholds(chunks, run):
    names = [k.removeprefix("residual.") for k in run.columns if k.startswith("residual.")]
    assert len(names) == 10 and "stw_tosmo.gos.q3" in names
    _, values = temporal(chunks, "/residuals/values")
    values = np.array(values)
    assert values.shape == (len(run.columns["t"]), 10)
    for k, r in enumerate(names):
        np.testing.assert_array_equal(values[:, k], run.columns[f"residual.{r}"])
    # constant thresholds are stored at their first and last row only, drawn as steps
    _, thr = temporal(chunks, "/residuals/stw_tosmo.gos.q3/threshold")
    assert len(thr) == 2 and np.allclose(np.array(thr).ravel(), 0.02)


def test_injected_fault_steps_at_onset(chunks, run):
    onset = run.summary["faults"][0]["onset"]
    times, values = temporal(chunks, "/joints/q3/injected/f1")
    values = np.array(values).ravel()
    assert values[0] == 0.0 and values[-1] == pytest.approx(0.05)
    assert times[np.flatnonzero(values > 0)[0]] == pytest.approx(onset, abs=1e-3)


def test_body_transforms_at_50_hz(chunks):
    times, _ = temporal(chunks, "/world/base/link1/link2", "Transform3D:quaternion")
    assert 100 <= len(times) <= 102  # 2 s at 50 Hz, plus the last row
    assert np.allclose(np.diff(times)[:-1], 0.02)


def test_faulty_module_coloured_then_isolated(chunks, run):
    times, colours = temporal(
        chunks, "/world/base/link1/link2/link3/visual/link3_plate_top", "Boxes3D:colors"
    )
    changes = [k for k in range(len(colours)) if k == 0 or colours[k] != colours[k - 1]]
    assert len(changes) == 3  # model colour, fault active, isolated (and the last row)
    assert times[changes[1]] == pytest.approx(run.summary["faults"][0]["onset"])
    assert times[changes[2]] == pytest.approx(run.summary["detections"][0]["time"])
    assert len({colours[k][0] for k in changes}) == 3


def test_events_and_documents(chunks, run):
    _, alarms = temporal(chunks, "/events/alarms", "TextLog:text")
    assert any("alarm stw_tosmo.gos.q3" in a[0] for a in alarms)
    _, decisions = temporal(chunks, "/events/decisions", "TextLog:text")
    assert "isolated as sensor fault on q3" in decisions[0][0]
    _, faults = temporal(chunks, "/events/faults", "TextLog:text")
    assert faults[0][0].startswith("fault f1 active")
    yaml = chunks["/scenario/yaml"][0].to_record_batch().column("TextDocument:text").to_pylist()
    assert "synthetic_sensor_bias" in yaml[0][0]


def test_properties_hold_seed_status_and_metrics(chunks):
    run = chunks["/__properties/run"][0].to_record_batch()
    seed = [n for n in run.schema.names if n.endswith("seed")]
    assert seed and run.column(seed[0]).to_pylist()[0][0] == 7
    metrics = chunks["/__properties/metrics"][0].to_record_batch()
    assert any(n.endswith("f1.detected") for n in metrics.schema.names)


def test_blueprint_has_the_views(rrd):
    reader = RrdReader(rrd)
    (bp,) = reader.blueprints()
    names = []
    for c in reader.stream(store=bp).to_chunks():
        rb = c.to_record_batch()
        if "ViewBlueprint:display_name" in rb.schema.names:
            names += [v[0] for v in rb.column("ViewBlueprint:display_name").to_pylist()]
    assert "arm" in names and "events" in names
    for j in ("q1", "q2", "q3", "q4", "q5"):
        assert f"{j} position" in names and f"{j} τ_cmd vs τ_act" in names
    assert "stw_tosmo.gos.q3" in names and "hgo.dos.q1" in names


def test_recordings_get_distinct_ids(run, tmp_path):
    a = write_recording(tmp_path / "a", run.model, run.columns, run.summary, run.scenario_yaml)
    b = write_recording(
        tmp_path / "b", run.model, run.columns, run.summary, "", recording_name="other"
    )
    ids = {RrdReader(p).recordings()[0].recording_id for p in (a, b)}
    assert len(ids) == 2


def test_bad_columns_are_refused(run, tmp_path):
    with pytest.raises(RecordingError, match="'t'"):
        write_recording(tmp_path, run.model, {"q.q1": np.zeros(3)}, run.summary, "")
    with pytest.raises(RecordingError, match="rows"):
        write_recording(tmp_path, run.model, {"t": np.zeros(3), "q.q1": np.zeros(2)}, {}, "")
