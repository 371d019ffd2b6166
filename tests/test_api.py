"""The public Python API (README "Python"): load with validated overrides, run with a
typed result, the quick-look plot, the sweep entry point, and the quickstart notebook
executed as a script."""

from __future__ import annotations

import runpy
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import anat_mj

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "scenarios" / "examples" / "sensor_bias.yaml"


def test_the_readme_call_and_its_refusal():
    r = anat_mj.run(str(EXAMPLE), seed=3, overrides={"duration": 8.0})
    assert r.summary.seed == 3 and r.summary.steps == 8000 and r.summary.status == "ok"
    fault = r.summary.fault("bias_q3")
    assert fault.isolated_as == ("sensor", "q3") and fault.isolation_correct
    df = r.to_pandas()
    assert df.shape[0] == 8000 and "q.q3" in df.columns and df.index.name == "t"
    assert r.joint("q").shape == (8000, 5)
    assert np.array_equal(r.joint("y")[:, 2], r.columns["y.q3"])
    with pytest.raises(anat_mj.ScenarioError, match=r"faults\[0\]\.onset"):
        anat_mj.run(str(EXAMPLE), overrides={"duration": 4.0})
    with pytest.raises(anat_mj.ScenarioError, match=r"overrides\['faults\[3\]\.joint'\]"):
        anat_mj.load(EXAMPLE, overrides={"faults[3].joint": "q2"})
    with pytest.raises(KeyError, match="no per-joint signal"):
        r.joint("torque")


def test_a_scenario_object_with_overrides_is_validated_again():
    scenario = anat_mj.load(EXAMPLE, overrides={"duration": 6.0})
    with pytest.raises(anat_mj.ScenarioError, match=r"faults\[0\]\.onset"):
        anat_mj.run(scenario, overrides={"faults[0].onset": 7.0})
    with pytest.raises(anat_mj.ScenarioError, match="seed"):
        anat_mj.run(scenario, seed=-1)


def test_save_plot_and_the_cli_plot(tmp_path):
    from anat_mj.cli.main import main

    r = anat_mj.run(str(EXAMPLE), overrides={"duration": 6.0})
    run_dir = r.save(tmp_path / "run")
    assert (run_dir / "summary.json").is_file() and not (run_dir / "run.rrd").exists()
    png = tmp_path / "look.png"
    fig = r.plot(png)
    assert png.stat().st_size > 10_000 and len(fig.axes) == 2 * 5
    assert main(["plot", str(run_dir)]) == 0 and (run_dir / "quicklook.png").is_file()
    assert main(["plot", str(tmp_path / "nothing")]) == 2
    # One result type, whose typed summary is what summary.json holds.
    import json

    from anat_mj.loop.batch import run_batch

    assert type(r) is type(run_batch([anat_mj.load(EXAMPLE, overrides={"duration": 6.0})])[0])
    written = json.loads((run_dir / "summary.json").read_text())
    assert written == json.loads(json.dumps(r.summary.to_dict())) and r.summary == written
    assert r.summary["metrics"]["bias_q3"]["detected"] == r.summary.fault("bias_q3").detected


def test_the_quickstart_notebook_runs(capsys):
    runpy.run_path(str(ROOT / "docs" / "quickstart.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "faults[0].onset" in out and "q3 post-fault RMSE" in out


def test_version_and_lazy_names():
    from anat_mj.cli.main import main

    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert set(anat_mj.__all__) <= set(dir(anat_mj))
    with pytest.raises(AttributeError):
        anat_mj.nope  # noqa: B018


def test_sweep_returns_its_results_table(tmp_path):
    result = anat_mj.sweep(ROOT / "scenarios" / "sweeps" / "ci_small.yaml", out=tmp_path, jobs=2)
    assert (result.ok, result.failed) == (8, 0)
    df = result.to_pandas()
    assert len(df) == 8 and set(df["faults[0].joint"]) == {"q2", "q3"}
    assert (df["status"] == "ok").all()


def test_run_folders_are_never_overwritten(tmp_path, monkeypatch, capsys):
    """anat-mj run writes a new runs/<name>/<UTC time>_seed<N> per run; an --out that
    holds a run is refused (exit 2, untouched) unless --force; replay and plot take
    runs/<name> as its newest run."""
    from anat_mj.cli.main import main
    from anat_mj.record.replay import newest_run, resolve

    monkeypatch.chdir(tmp_path)
    example = str(ROOT / "scenarios" / "examples" / "fault_free.yaml")
    assert main(["run", example, "--no-rerun", "--seed", "4"]) == 0
    assert main(["run", example, "--seed", "4"]) == 0
    runs = sorted((tmp_path / "runs" / "fault_free").iterdir())
    assert len(runs) == 2 and all(r.name.split("_seed")[1].startswith("4") for r in runs)
    assert newest_run(tmp_path / "runs" / "fault_free") == runs[-1]
    assert resolve(tmp_path / "runs" / "fault_free") == runs[-1] / "run.rrd"
    out = tmp_path / "mine"
    assert main(["run", example, "--out", str(out), "--no-rerun"]) == 0
    before = (out / "summary.json").read_bytes()
    capsys.readouterr()
    assert main(["run", example, "--out", str(out), "--no-rerun", "--seed", "9"]) == 2
    assert "--force" in capsys.readouterr().err and (out / "summary.json").read_bytes() == before
    assert main(["run", example, "--out", str(out), "--no-rerun", "--seed", "9", "--force"]) == 0
    assert (out / "summary.json").read_bytes() != before
    assert main(["plot", str(tmp_path / "runs" / "fault_free")]) == 0
    assert (runs[-1] / "quicklook.png").is_file()
