"""Bad input at every boundary of the CLI: exit 2, one ``anat-mj: error:`` line per
problem naming the file and the key path, no traceback, nothing left on disk."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from anat_mj.cli.main import main

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "scenarios" / "examples" / "sensor_bias.yaml"
CALIBRATION = EXAMPLE.with_name("sensor_bias.calibration.json")


def _scenario(**changes) -> dict:
    """The sensor-bias example, short, with its calibration by absolute path."""
    data = yaml.safe_load(EXAMPLE.read_text())
    data.update(duration=0.3)
    data["faults"][0]["onset"] = 0.1
    data["fdi"]["detector"]["calibration"] = str(CALIBRATION)
    for key, value in changes.items():
        node = data
        *head, last = key.split(".")
        for part in head:
            node = node[int(part)] if part.isdigit() else node.setdefault(part, {})
        if isinstance(node, list):
            node[int(last)] = value
        else:
            node[last] = value
    return data


def _invalid(argv: list[str], capsys, *expected: str) -> str:
    """Run the CLI; assert exit 2 and one error line holding every ``expected``."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert lines and all(line.startswith("anat-mj: error: ") for line in lines), err
    assert "Traceback" not in err
    for text in expected:
        assert text in err, err
    return err


def _run_bad(tmp_path: Path, capsys, text: str, *expected: str) -> None:
    path = tmp_path / "s.yaml"
    path.write_text(text)
    out = tmp_path / "run"
    _invalid(["run", str(path), "--out", str(out), "--no-rerun"], capsys, str(path), *expected)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]


@pytest.mark.parametrize(
    "text, expected",
    [
        ("name: x\nduration: [0.5\n", "malformed YAML at line 3, column 1"),
        ("name: x\nduration: 0.5\nduration: 1.0\n", "line 3, column 1: duplicate key 'duration'"),
        ("name: x\nfaults:\n  - {onset: 1, onset: 2}\n", "duplicate key 'onset'"),
    ],
)
def test_yaml_errors_are_one_line(tmp_path, capsys, text, expected):
    _run_bad(tmp_path, capsys, text, expected)


@pytest.mark.parametrize(
    "key, value, expected",
    [
        ("duration", True, "duration: expected a number, got True"),
        ("seed", True, "seed: expected a number, got True"),
        ("faults.0.magnitude", True, "faults[0].magnitude: expected a number, got True"),
        ("reference.frequency", True, "reference.frequency: expected a number, got True"),
        ("initial.q", {"q2": True}, "initial.q.q2: expected a number, got True"),
        ("robot", {"model": "anat5", "trunk": 2}, "robot: expected either model or trunk"),
        ("controller.kp", "high", "controller: bad parameters for 'pd'"),
        ("controller.kp", [1.0, 2.0], "controller: kp: expected a number >= 0 or a list of 5"),
        ("fdi.observer", {"type": "stw_uio", "f_plus": [1, 2]}, "fdi.observer: stw_uio.f_plus"),
        ("controller.kp", [True, 5.8, 5.8, 5.8, 5.8], "kp: expected numbers, not booleans"),
        (
            "fdi.observer",
            {"type": "stw_uio", "f_plus": [10, True, 100, 100, 100]},
            "stw_uio.f_plus: expected numbers, not booleans",
        ),
        (
            "controller",
            {"type": "smc_ftc", "nu": [True, 2.1, 2.1, 2.1, 2.1]},
            "expected numbers, not booleans",
        ),
        ("fdi.detector.calibration", 3, "fdi.detector: calibration: expected a file name"),
        ("fdi.detector.calibration", "nope.json", "nope.json: expected a calibration file"),
    ],
)
def test_bad_values_name_the_key_path(tmp_path, capsys, key, value, expected):
    _run_bad(tmp_path, capsys, yaml.safe_dump(_scenario(**{key: value})), expected)


@pytest.mark.parametrize(
    "content, expected",
    [
        ("{not json", "expected a calibration file in JSON"),
        ('{"version": 1}', "thresholds: missing"),
        ('{"thresholds": [1, 2]}', "thresholds: expected a mapping"),
        ('{"thresholds": {"foo": 1.0}}', "missing residual(s) ['stw_tosmo.gos.q1'"),
        ("bad value", "thresholds.stw_tosmo.gos.q1: expected a number >= 0, got 'x'"),
        ("negative", "thresholds.stw_tosmo.gos.q1: expected a number >= 0, got -1"),
    ],
)
def test_bad_calibration_file_is_caught_before_the_run(tmp_path, capsys, content, expected):
    names = json.loads(CALIBRATION.read_text())["thresholds"]
    if content in ("bad value", "negative"):
        content = json.dumps(
            {"thresholds": {n: "x" if content == "bad value" else -1 for n in names}}
        )
    calibration = tmp_path / "c.json"
    calibration.write_text(content)
    scenario = tmp_path / "s.yaml"
    scenario.write_text(yaml.safe_dump(_scenario(**{"fdi.detector.calibration": "c.json"})))
    out = tmp_path / "run"
    argv = ["run", str(scenario), "--out", str(out), "--no-rerun"]
    _invalid(argv, capsys, str(scenario), "fdi.detector", str(calibration), expected)
    assert not out.exists()


def test_default_run_directory_stays_under_runs(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scenario(name="../escape")))
    _invalid(["run", str(path), "--no-rerun"], capsys, str(path), "name: expected a plain folder")
    assert [p.name for p in tmp_path.iterdir()] == ["s.yaml"]


@pytest.mark.parametrize("target", ["missing/m.xml", "."])
def test_model_output_that_cannot_be_written(tmp_path, capsys, target):
    _invalid(["model", "-o", str(tmp_path / target)], capsys, "-o ")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "option, expected",
    [
        (["--rate", "2"], "--rate: expected a number in (0, 1)"),
        (["--margin", "0.5"], "--margin: expected a finite number >= 1"),
        (["-j", "0"], "-j/--jobs: expected an integer >= 1"),
        (["--seed0", "-1"], "--seed0: expected an integer >= 0"),
    ],
)
def test_calibrate_options_checked_before_any_run(tmp_path, capsys, option, expected):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(_scenario()))
    _invalid(["calibrate", str(path), "--runs", "1", *option], capsys, expected)
    assert [p.name for p in tmp_path.iterdir()] == ["s.yaml"]


SWEEP_SET = "set:\n  duration: 0.3\n  faults[0].onset: 0.1\n"


def _sweep(tmp_path: Path, text: str) -> Path:
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(_scenario()))
    path = tmp_path / "sw.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "text, expected",
    [
        ("", "empty file, expected a sweep mapping"),
        ("base: base.yaml\nseeds: 1\nseeds: 2\n", "duplicate key 'seeds'"),
        (
            "base: base.yaml\nrandom:\n  count: 2\n  faults[0].magnitude: {uniform: [0, .inf]}\n",
            "random.faults[0].magnitude.uniform: expected two finite numbers",
        ),
        (
            "base: base.yaml\ngrid:\n  faults[0].magnitude: [.nan]\n",
            "grid.faults[0].magnitude: expected finite numbers",
        ),
        ("base: base.yaml\nname: [a]\n", "name: expected a string"),
        ("base: base.yaml\nname: ../escape\n", "name: expected a plain folder name"),
        (
            "base: base.yaml\n" + SWEEP_SET + "  fdi.detector.calibration: nope.json\n",
            "fdi.detector: nope.json: expected a calibration file",
        ),
        (
            "base: base.yaml\ngrid:\n  seed: [1, 2]\ngroup_by: [seed, metrics.x]\n",
            "group_by[1]: cannot group by 'metrics.x'; expected some of",
        ),
    ],
)
def test_bad_sweep_files(tmp_path, capsys, monkeypatch, text, expected):
    monkeypatch.chdir(tmp_path)
    path = _sweep(tmp_path, text)
    _invalid(["sweep", str(path), "--dry-run"], capsys, str(path), expected)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["base.yaml", "sw.yaml"]


def test_resume_refuses_another_sweeps_directory(tmp_path, capsys):
    path = _sweep(tmp_path, "name: mine\nbase: base.yaml\n" + SWEEP_SET)
    out = tmp_path / "out"
    out.mkdir()
    files = {"sweep.json": '{"name": "theirs"}', "results.jsonl": '{"run_id": "x"}\n'}
    for name, text in files.items():
        (out / name).write_text(text)
    argv = ["sweep", str(path), "--out", str(out), "--resume", "--no-progress"]
    _invalid(argv, capsys, f"--out {out}: holds sweep 'theirs', not 'mine'")
    assert {p.name: p.read_text() for p in out.iterdir()} == files


def test_unknown_group_by_refused_before_any_run(tmp_path, capsys):
    path = _sweep(tmp_path, "base: base.yaml\n" + SWEEP_SET)
    out = tmp_path / "out"
    argv = ["sweep", str(path), "--out", str(out), "--group-by", "seed,nope"]
    _invalid(argv, capsys, "--group-by: cannot group by 'nope'; expected some of")
    assert not out.exists()


def test_sweep_refuses_a_folder_that_is_not_a_sweep(tmp_path, capsys):
    path = _sweep(tmp_path, "base: base.yaml\n" + SWEEP_SET)
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("keep")
    argv = ["sweep", str(path), "--out", str(out), "--no-progress"]
    _invalid(argv, capsys, f"--out {out}: exists and is not a sweep directory")
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize(
    "name, content, expected",
    [
        ("results.parquet", "garbage", "results.parquet: expected a results table"),
        ("sweep.json", "{bad", "sweep.json: expected a JSON object"),
    ],
)
def test_report_on_corrupt_sweep_files(tmp_path, capsys, name, content, expected):
    (tmp_path / "results.jsonl").write_text('{"run_id": "a", "status": "ok"}\n')
    (tmp_path / name).write_text(content)
    _invalid(["report", str(tmp_path)], capsys, str(tmp_path / name), expected)
    assert not (tmp_path / "report").exists()


def test_report_out_is_a_file(tmp_path, capsys):
    (tmp_path / "results.jsonl").write_text('{"run_id": "a", "status": "ok"}\n')
    (tmp_path / "f").write_text("x")
    _invalid(["report", str(tmp_path), "--out", str(tmp_path / "f")], capsys, "is not a directory")


def test_replay_port_out_of_range(tmp_path, capsys):
    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"")
    _invalid(["replay", str(tmp_path), "--web", "--port", "65535"], capsys, "--port: expected")


def test_every_line_of_a_multi_error_message_is_prefixed(tmp_path, capsys):
    text = yaml.safe_dump(_scenario(duration=-1, seed=-1))
    _run_bad(tmp_path, capsys, text, "s.yaml: duration:", "s.yaml: seed:")


def test_still_valid_inputs_load(tmp_path):
    """What the stricter checks must not refuse: YAML's ``1e-3`` (a string), a whole
    float for an integer, a merge key overriding a key, a model restating its modules."""
    from anat_mj.loop.validate import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text(
        "name: s\nduration: 0.3\ntimestep: 1e-3\nseed: 2.0\n"
        "robot: {model: anat5, trunk: 4, wrist: false}\n"
        "initial: {q: &q0 {q2: 0.1}, qd: {<<: *q0, q2: 0.0}}\n"
    )
    scenario = load_scenario(path)
    assert (scenario.timestep, scenario.seed, scenario.initial.qd) == (0.001, 2, {"q2": 0.0})


@pytest.mark.parametrize(
    "argv,expected",
    [
        (["compare", str(EXAMPLE), "-j", "0"], "-j/--jobs: expected an integer >= 1, got 0"),
        (["fdi-tables", "--runs", "0"], "--runs: expected an integer >= 1, got 0"),
        (["fdi-tables", "-j", "-2"], "-j/--jobs: expected an integer >= 1, got -2"),
    ],
)
def test_compare_and_fdi_tables_options_checked_before_any_run(tmp_path, capsys, argv, expected):
    out = tmp_path / "report.md"
    _invalid([*argv, "-o", str(out)], capsys, expected)
    assert not out.exists()
