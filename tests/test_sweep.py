"""Sweep files: key paths, expansion, run ids, validation and bad inputs (no runs)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
import yaml

from anat_mj.cli.sweep import main
from anat_mj.sweeps.keypath import KeyPathError, parse_key_path, set_path
from anat_mj.sweeps.spec import SweepError, expand, load_sweep, parse_sweep, run_id_of
from anat_mj.sweeps.validate import validate_points
from anat_mj.sweeps.worker import flatten

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "scenarios" / "examples"
SHORT = {"duration": 1.0, "faults[0].onset": 0.5, "output.settling_time": 0.2}


def sweep_of(**data) -> object:
    data.setdefault("base", str(EXAMPLES / "sensor_bias.yaml"))
    data.setdefault("set", dict(SHORT))
    return parse_sweep(data, "test.yaml", REPO)


def test_key_paths():
    assert parse_key_path("faults[0].joint") == ("faults", 0, "joint")
    assert parse_key_path("controller.kp[1]") == ("controller", "kp", 1)
    for bad in ("", "a..b", "[0].a", "a.", "a[x]", "a b"):
        with pytest.raises(KeyPathError):
            parse_key_path(bad)
    data = {"faults": [{"joint": "q1"}], "duration": 1.0}
    set_path(data, "faults[0].joint", "q2")
    set_path(data, "fdi.observer.type", "hgo")  # missing mappings are created
    assert data["faults"][0]["joint"] == "q2"
    assert data["fdi"] == {"observer": {"type": "hgo"}}
    with pytest.raises(KeyPathError, match="out of range"):
        set_path(data, "faults[1].joint", "q2")
    with pytest.raises(KeyPathError, match="not a mapping"):
        set_path(data, "duration.x", 1)


def test_grid_zip_random_seeds_expand_in_order():
    sweep = sweep_of(
        grid={"faults[0].joint": ["q2", "q3"], "faults[0].magnitude": [0.01, 0.02, 0.05]},
        zip={"sensors.noise_std": [0.0, 1e-4], "fdi.detector.startup": [0.1, 0.2]},
        random={"count": 2, "faults[0].onset": {"uniform": [0.3, 0.6]}},
        seeds=2,
    )
    points, dropped = expand(sweep)
    assert dropped == 0 and len(points) == 2 * 3 * 2 * 2 * 2
    first = points[0]
    assert first.values["faults[0].joint"] == "q2" and first.values["seed"] == 2
    assert points[1].values["seed"] == 3  # seeds are the innermost loop
    assert first.scenario["faults"][0]["onset"] == first.values["faults[0].onset"]
    assert first.scenario["sensors"]["noise_std"] == 0.0
    assert len({p.run_id for p in points}) == len(points)
    assert sweep.axes[-1] == "seed" and sweep.default_group_by == list(sweep.grid)
    # Deterministic: the same file expands to the same ids; another sweep seed does not.
    again, _ = expand(sweep_of(**{k: v for k, v in _raw(sweep).items()}))
    assert [p.run_id for p in again] == [p.run_id for p in points]
    other, _ = expand(sweep_of(**{**_raw(sweep), "seed": 1}))
    assert [p.run_id for p in other] != [p.run_id for p in points]


def _raw(sweep) -> dict:
    return {
        "grid": sweep.grid,
        "zip": sweep.zipped,
        "random": {"count": sweep.count, **{a.key: {a.dist: list(a.args)} for a in sweep.random}},
        "seeds": sweep.seeds,
    }


def test_random_distributions_and_common_draws():
    sweep = sweep_of(
        grid={"faults[0].joint": ["q2", "q3"]},
        random={
            "count": 50,
            "faults[0].magnitude": {"loguniform": [0.001, 0.1]},
            "sensors.noise_std": {"normal": [1e-4, 1e-5]},
            "fdi.detector.startup": {"choice": [0.1, 0.2]},
            "seed": {"integers": [0, 3]},
        },
    )
    points, dropped = expand(sweep)
    mags = [p.values["faults[0].magnitude"] for p in points]
    assert all(0.001 <= m <= 0.1 for m in mags)
    assert {p.values["fdi.detector.startup"] for p in points} == {0.1, 0.2}
    assert all(0 <= p.seed <= 3 and p.scenario["seed"] == p.seed for p in points)
    # Common random numbers: both joints see the same draws.
    q2 = [p.values["faults[0].magnitude"] for p in points if p.values["faults[0].joint"] == "q2"]
    q3 = [p.values["faults[0].magnitude"] for p in points if p.values["faults[0].joint"] == "q3"]
    assert q2 == q3 and len(points) + dropped == 100


def test_run_id_is_a_hash_of_scenario_and_seed():
    a = {"name": "x", "duration": 1.0, "seed": 0}
    assert run_id_of(a, 0) == run_id_of(dict(reversed(list(a.items()))), 0)
    assert run_id_of(a, 0) != run_id_of(a, 1)
    assert run_id_of(a, 0) != run_id_of({**a, "duration": 2.0}, 0)
    sweep = sweep_of(grid={"seed": [1, 1, 2]})
    points, dropped = expand(sweep)
    assert [p.seed for p in points] == [1, 2] and dropped == 1


def test_validation_once_per_distinct_scenario():
    sweep = sweep_of(grid={"faults[0].joint": ["q2", "q3"]}, seeds=5)
    points, _ = expand(sweep)
    stats = validate_points(points, sweep.source)
    assert stats.runs == 10 and stats.distinct == 2


def test_flatten():
    flat = flatten({"metrics": {"f": {"detected": True, "isolated_as": None}},
                    "tracking_rmse": None, "x": float("nan"), "l": [1, 2]})  # fmt: skip
    assert flat == {"metrics.f.detected": True, "x": None, "l": [1, 2]}


def test_fault_columns_are_keyed_by_position_not_by_id():
    """A fault whose id embeds a joint (bias_q3) swept onto q2 keeps one set of
    columns, fault0.*, with its id as a value; lists are list values."""
    from anat_mj.sweeps.worker import metric_columns

    summary = {
        "faults": [{"id": "bias_q3", "target": "sensor", "joint": "q2", "type": "bias",
                    "magnitude": 0.1, "onset": 1.0, "profile": "abrupt"}],
        "metrics": {"bias_q3": {"detected": True, "isolated_as": {"target": "sensor",
                                "joint": "q2"}, "residuals_fired": ["a", "b"]}},
        "false_alarms": 0,
    }  # fmt: skip
    cols = metric_columns(summary)
    assert cols["fault0.id"] == "bias_q3" and cols["fault0.joint"] == "q2"
    assert cols["fault0.isolated_as.joint"] == "q2" and cols["fault0.residuals_fired"] == ["a", "b"]
    assert not any(k.startswith(("metrics.", "faults.")) for k in cols)


def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


BASE = str(EXAMPLES / "sensor_bias.yaml")
BAD = [
    ({"grid": {"sensors.noize_std": [0.1]}}, "sensors.noize_std"),
    ({"grid": {"faults[2].joint": ["q2"]}}, "grid.faults[2].joint"),
    ({"zip": {"faults[0].joint": ["q2", "q3"], "faults[0].magnitude": [0.1]}}, "zip"),
    ({"random": {"count": 3, "faults[0].magnitude": {"gamma": [1, 2]}}}, "random.faults"),
    ({"random": {"count": 3, "faults[0].magnitude": {"uniform": [2, 1]}}}, "uniform"),
    ({"random": {"faults[0].magnitude": {"uniform": [1, 2]}}}, "random.count"),
    ({"grid": {"faults[0].joint": ["q2", "q9"]}}, "faults[0].joint"),
    ({"grid": {"faults[0].onset": [0.5, 5.0]}}, "faults[0].onset"),
    ({"grid": {"seed": [0, -1]}}, "seed"),
    ({"gird": {}}, "gird"),
    ({"seeds": 0}, "seeds"),
]


@pytest.mark.parametrize(("extra", "key"), BAD)
def test_bad_sweeps_exit_2_naming_file_and_key(tmp_path, capsys, extra, key):
    path = _write(tmp_path, {"base": BASE, "set": SHORT, **extra})
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and key in err, err
    assert not (tmp_path / "out").exists()  # nothing ran, nothing written


def test_bad_combination_names_the_run(tmp_path, capsys):
    path = _write(tmp_path, {"base": BASE, "set": SHORT, "grid": {"faults[0].joint": ["q2", "q9"]}})
    assert main(["sweep", str(path), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "faults[0].joint='q9'" in err and "run " in err


def test_shipped_sweeps_validate():
    for path in sorted((REPO / "scenarios" / "sweeps").glob("*.yaml")):
        sweep = load_sweep(path)
        points, _ = expand(sweep)
        validate_points(points, sweep.source)


def test_base_path_missing(tmp_path, capsys):
    path = _write(tmp_path, {"base": "nope.yaml"})
    assert main(["sweep", str(path)]) == 2
    assert "base" in capsys.readouterr().err
    with pytest.raises(SweepError):
        load_sweep(path)


def test_signature_tables_from_result_rows():
    """The measured signature table: rows are true faults, entries the share of runs in
    which each residual fired; list columns may come back as JSON text."""
    from anat_mj.sweeps.summary import signature_tables

    names = ["obs.gos.q1", "obs.gos.q2"]

    def row(joint: str, fired: list[str]) -> dict:
        return {"status": "ok", "residuals": json.dumps(names),
                "fault0.detected": True, "fault0.residuals_fired": fired,
                "fault0.target": "sensor", "fault0.joint": joint}  # fmt: skip

    rows = [row("q1", ["obs.gos.q2"]), row("q2", ["obs.gos.q1"]), row("q2", [])]
    table = signature_tables(rows)["obs.gos"]
    assert table == [
        {"fault \\ residual": "sensor/q1", "q1": 0.0, "q2": 1.0},
        {"fault \\ residual": "sensor/q2", "q1": 0.5, "q2": 0.0},
    ]


def test_differently_tuned_observers_get_their_own_signature_table():
    from anat_mj.sweeps.driver import observer_label
    from anat_mj.sweeps.summary import signature_tables

    def scenario(**observer) -> dict:
        return {"fdi": {"observer": {"type": "stw_uio", "scheme": "dos", **observer}}}

    assert observer_label(scenario()) == "stw_uio"
    assert observer_label(scenario(filter_tau=0.5)) == "stw_uio(filter_tau=0.5)"
    assert observer_label({"name": "no fdi"}) is None
    names = ["stw_uio.dos.tau1", "stw_uio.dos.tau2"]

    def row(observer: str, fired: list[str]) -> dict:
        return {"status": "ok", "residuals": names, "observer": observer,
                "fault0.detected": True, "fault0.residuals_fired": fired,
                "fault0.target": "actuator", "fault0.joint": "q2"}  # fmt: skip

    tables = signature_tables([row("stw_uio", []), row("stw_uio(filter_tau=0.5)", names[1:])])
    assert sorted(tables) == ["stw_uio.dos", "stw_uio.dos (filter_tau=0.5)"]
    assert tables["stw_uio.dos"][0]["tau2"] == 0.0
    assert tables["stw_uio.dos (filter_tau=0.5)"][0]["tau2"] == 1.0


def test_run_ids_survive_moving_the_checkout_and_follow_the_calibration(tmp_path):
    """A base's calibration resolves to an absolute path; the id must not hold it."""
    thesis = REPO / "scenarios" / "thesis"
    names = ("ch3_stw_uio_fault_free.yaml", "ch3_stw_uio_fault_free.calibration.json")

    def ids_in(folder: Path) -> list[str]:
        (folder / "scenarios").mkdir(parents=True)
        for name in names:
            shutil.copy(thesis / name, folder / "scenarios" / name)
        sweep = folder / "s.yaml"
        sweep.write_text(f"base: scenarios/{names[0]}\nseeds: 2\n")
        return [p.run_id for p in expand(load_sweep(sweep))[0]]

    first, moved = ids_in(tmp_path / "a"), ids_in(tmp_path / "b")
    assert first == moved and len(set(first)) == 2
    calibration = tmp_path / "b" / "scenarios" / names[1]
    calibration.write_text(calibration.read_text().replace("}", ', "note": "recalibrated"}', 1))
    sweep = load_sweep(tmp_path / "b" / "s.yaml")
    assert not set(first) & {p.run_id for p in expand(sweep)[0]}
