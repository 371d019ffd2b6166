"""The thesis FDI scenarios (scenarios/thesis/), shortened, with their committed
calibration, default noise and model mismatch: tables 3.1 and 4.1, no false alarms,
and the observers' information separation."""

from __future__ import annotations

import numpy as np
import pytest
from stage_spies import reachable_ids

from anat_mj.analysis.thesis_fdi import SCHEMES, THESIS_DIR, measure, report, run_one, scaled
from anat_mj.loop.runner import run_scenario
from anat_mj.loop.validate import parse_scenario
from anat_mj.observers import OBSERVERS

BY_KEY = {s.key: s for s in SCHEMES}
SHORT, ONSET = 6.0, 3.0  # [s]: the 40 s / 15 s thesis runs scaled down (startup 1–2 s)


@pytest.mark.slow
@pytest.mark.parametrize("key", ["ch4_gos", "ch3_hgo", "ch3_hgo_exp"])
def test_shortened_thesis_scenarios_give_the_table(key):
    scheme = BY_KEY[key]
    res = measure((scheme,), runs=2, jobs=2, duration=SHORT, onset=ONSET)[key]
    m, expected = np.array(res["matrix"]), np.array(scheme.expected)
    assert np.array_equal(m, expected), m
    for f in res["faults"]:
        m = f["metrics"]
        assert not f["alarm_before_onset"], f["source"]
        assert m["isolation_correct"] and m["detection_delay"] < 0.05, (f["source"], m)
    assert [f["false_alarms"] for f in res["free"]] == [0, 0]
    text = report({key: res}, "anat-mj fdi-tables", 2)
    assert f"table {scheme.table}" in text and ("| yes |" in text) == res["equal"]


@pytest.mark.slow
def test_stw_uio_with_the_slower_filter_gives_table_3_2():
    """At p = 0.5 s the 2 N·m faults clear the calibrated thresholds (the floor falls as
    1/p): table 3.2 exactly, each fault isolated; at 0.2 s d2 and d3 are missed
    (docs/results/fdi.md)."""
    scheme = BY_KEY["ch3_stw_uio_p05"]
    res = measure((scheme,), runs=2, jobs=2, duration=10.0, onset=3.0)[scheme.key]
    assert np.array_equal(np.array(res["matrix"]), np.eye(5, dtype=int)), res["matrix"]
    for f in res["faults"]:
        assert not f["alarm_before_onset"] and f["metrics"]["isolation_correct"], f["source"]
    assert [f["false_alarms"] for f in res["free"]] == [0, 0]


def test_actuator_figures_are_computed():
    path = THESIS_DIR / "ch3_stw_uio_actuator_q1.yaml"
    out = run_one((str(path), scaled(path, 1.5, 0.5), None))
    assert out["fault"]["joint"] == "q1" and len(out["fired"]) == 5
    assert np.isfinite(out["rmse_ratio"]) and np.isfinite(out["mean_error_ratio"])


def test_every_thesis_scenario_loads_with_noise_and_mismatch():
    for s in SCHEMES:
        for path in (*s.fault_scenarios(), s.fault_free()):
            data = scaled(path)
            assert "sensors" not in data and "model_error" not in data, path  # defaults on
            sc = parse_scenario(data, str(path))
            assert sc.model_error.mass > 0 and sc.robot.model == "anat5"
            assert s.fault_free().with_suffix(".calibration.json").exists()


@pytest.mark.parametrize("name", ["hgo", "hgo_exp", "stw_uio", "stw_tosmo", "momentum"])
def test_observers_reach_only_y_tau_and_the_nominal_model(name, monkeypatch):
    """Everything an observer can reach while it updates excludes the plant's MjModel
    and MjData (the true model): it works from y, τ_cmd and the nominal model only."""
    from anat_mj.plant import plant as plant_module

    plants: list[object] = []
    seen: list[set[int]] = []
    cls = OBSERVERS[name]
    init, update = plant_module.Plant.__init__, cls.update

    def spy_init(self, *a, **k):
        init(self, *a, **k)
        plants.append(self)

    def spy_update(self, t, y, tau):
        if len(seen) < 2:
            seen.append(reachable_ids([self, y, tau]))
        return update(self, t, y, tau)

    monkeypatch.setattr(plant_module.Plant, "__init__", spy_init)
    monkeypatch.setattr(cls, "update", spy_update)
    path = THESIS_DIR / "ch4_gos_sensor_q1.yaml"
    data = scaled(path, 0.01, 0.005)
    data["fdi"]["observer"] = {"type": name}
    data["fdi"]["detector"] = {"type": "threshold", "threshold": 1.0}
    run_scenario(parse_scenario(data, str(path)))
    plant = plants[-1]
    truth = {id(plant), id(plant.model), id(plant.data)}
    assert len(seen) == 2
    for ids in seen:
        assert not (ids & truth), f"{name} can reach the plant"
