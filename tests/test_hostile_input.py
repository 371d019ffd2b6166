"""Hostile input, runaway runs and stale calibrations (issue 15), run as a user would:
the ``anat-mj`` command in a subprocess. Each is refused with exit 2 in under 5 s and
200 MB, with no traceback, and leaves nothing on disk."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "scenarios" / "examples"
EXAMPLE = EXAMPLES / "sensor_bias.yaml"
CALIBRATION = EXAMPLES / "sensor_bias.calibration.json"

TIME_LIMIT_S = 5.0
RSS_LIMIT_MB = 200.0
#: Address-space cap of the child: a safety net, so that a regression fails the test
#: instead of exhausting the machine (the measured peak RSS is what the test asserts).
_AS_CAP = 4 * 2**30


#: The child caps its own address space before it imports anything, and writes its
#: peak resident memory (VmHWM of /proc/self/status, the memory of its own executable
#: image) when it exits. ru_maxrss cannot serve: a forked child's counts the copy of
#: this (possibly large) test process it was before its exec.
_CHILD = (
    "import atexit, os, resource, runpy, sys; "
    f"resource.setrlimit(resource.RLIMIT_AS, ({_AS_CAP}, {_AS_CAP})); "
    "hwm = os.environ.pop('ANAT_MJ_TEST_HWM'); "
    "atexit.register(lambda: open(hwm, 'w').write(open('/proc/self/status').read())); "
    "sys.argv[0] = 'anat-mj'; runpy.run_module('anat_mj.cli.main', run_name='__main__')"
)


def _peak_mb(status_file: Path) -> float:
    """VmHWM [MB] from the child's /proc status; inf if it did not get to write it."""
    if not status_file.exists():
        return float("inf")
    for line in status_file.read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("inf")


def anat_mj(args: list[str], cwd: Path, env: dict[str, str] | None = None):
    """Run ``anat-mj ARGS`` in ``cwd``; return (exit code, stderr, seconds, peak RSS MB).
    The child is killed at the time limit (the test then fails on its exit code)."""
    if env is None:  # a user's fresh shell: not the folders this test process searched
        env = {k: v for k, v in os.environ.items() if k != "ANAT_MJ_PLUGIN_PATH"}
    # stderr and the peak-memory report go to scratch files outside the test's folder
    # (which must stay as it was)
    scratch = Path(tempfile.mkdtemp(prefix="anat-mj-hwm-"))
    env = {**env, "ANAT_MJ_TEST_HWM": str(scratch / "status")}
    with open(os.devnull, "wb") as out, tempfile.TemporaryFile() as err:
        t0 = time.monotonic()
        child = subprocess.Popen(
            [sys.executable, "-c", _CHILD, *args],
            cwd=cwd,
            stdout=out,
            stderr=err,
            env=env,
        )
        deadline = t0 + TIME_LIMIT_S + 5  # room to see how far past the limit it went
        while True:
            pid, status = os.waitpid(child.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() > deadline:
                os.kill(child.pid, signal.SIGKILL)
                pid, status = os.waitpid(child.pid, 0)
                break
            time.sleep(0.01)
        seconds = time.monotonic() - t0
        child.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        text = err.read().decode("utf-8", "replace")
    peak = _peak_mb(scratch / "status")
    shutil.rmtree(scratch, ignore_errors=True)
    return child.returncode, text, seconds, peak


def refused(tmp_path: Path, args: list[str], *expected: str) -> str:
    """Assert the issue's bar for one hostile input; return stderr."""
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    code, err, seconds, rss = anat_mj(args, tmp_path)
    after = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    print(f"{args}: exit {code} in {seconds:.2f} s, peak RSS {rss:.0f} MB")  # for the report
    assert code == 2, err
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line]
    assert lines and all(line.startswith("anat-mj: error: ") for line in lines), err
    for text in expected:
        assert text in err, err
    assert seconds < TIME_LIMIT_S, f"{seconds:.2f} s"
    assert rss < RSS_LIMIT_MB, f"{rss:.0f} MB"
    assert after == before, "left files behind"
    return err


def short_example(**changes: object) -> dict:
    """The sensor-bias example, 0.3 s, with every changed key (dotted) applied."""
    data = yaml.safe_load(EXAMPLE.read_text())
    data.update(duration=0.3)
    data["faults"][0]["onset"] = 0.1
    for key, value in changes.items():
        node = data
        *head, last = key.split(".")
        for part in head:
            node = node.setdefault(part, {})
        node[last] = value
    return data


def with_calibration(tmp_path: Path, data: dict) -> Path:
    """``data`` as s.yaml next to a copy of the example's calibration."""
    shutil.copy(CALIBRATION, tmp_path / "sensor_bias.calibration.json")
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def alias_bomb() -> str:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]")
    return "name: bomb\nduration: 1.0\n" + "\n".join(lines) + "\n"


def test_alias_bomb(tmp_path):
    (tmp_path / "s.yaml").write_text(alias_bomb())
    refused(tmp_path, ["run", "s.yaml"], "s.yaml: refused at line 7, column 10: aliases expand")


def test_5000_deep_nesting(tmp_path):
    (tmp_path / "s.yaml").write_text("name: x\nduration: " + "[" * 5000 + "]" * 5000 + "\n")
    refused(tmp_path, ["run", "s.yaml"], "s.yaml: refused at line 2, column", "nesting deeper")


def test_huge_duration(tmp_path):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(short_example(duration=1e9, faults=[])))
    shutil.copy(CALIBRATION, tmp_path)
    err = refused(tmp_path, ["run", "s.yaml"], "duration, timestep:", "1e+12 physics steps")
    assert "--max-steps" in err


def test_tiny_timestep_in_a_10_s_run(tmp_path):
    data = {"name": "x", "duration": 10.0, "timestep": 1e-7}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    refused(tmp_path, ["run", "s.yaml"], "duration, timestep:", "1e+08 physics steps")


def test_stale_calibration(tmp_path):
    with_calibration(tmp_path, short_example(**{"sensors.noise_std": 0.001}))
    err = refused(
        tmp_path,
        ["run", "s.yaml", "--no-rerun"],
        "fdi.detector.calibration:",
        "is stale",
        "sensors.noise_std",
        "anat-mj calibrate s.yaml",
        "--allow-stale-calibration",
    )
    assert err.count("anat-mj: error:") == 1


def test_latin1_file(tmp_path):
    (tmp_path / "s.yaml").write_bytes("name: caf\u00e9\nduration: 1.0\n".encode("latin-1"))
    refused(tmp_path, ["run", "s.yaml"], "s.yaml: not UTF-8 text: byte 0xe9 at offset 9")


def test_calibrate_runs_that_cannot_resolve_the_rate(tmp_path):
    shutil.copy(EXAMPLE, tmp_path / "s.yaml")
    shutil.copy(CALIBRATION, tmp_path)
    refused(
        tmp_path,
        ["calibrate", "s.yaml", "--runs", "4", "--rate", "1e-5"],
        "--runs 4, --rate 1e-05: 4 run(s) of 9000 samples",
        "expected at least 100000: use --runs 12 or more",
    )


@pytest.mark.parametrize(
    "key, right",
    [("duraton", "duration"), ("sensors.noise_sd", "noise_std"), ("controller.kpp", "kp")],
)
def test_key_typo_names_the_right_key(tmp_path, key, right):
    data = short_example(**{key: 1.0})
    if key == "duraton":
        del data["duration"]
    with_calibration(tmp_path, data)
    refused(tmp_path, ["run", "s.yaml"], f"did you mean {right!r}?")


def test_plugin_beside_its_scenario_is_found_without_pythonpath(tmp_path):
    folder = tmp_path / "scenarios"
    folder.mkdir()
    (folder / "my_ctrl.py").write_text(
        "from anat_mj.control.pd import PDController\n\n\nclass Mine(PDController):\n"
        '    """A PD under a user\'s own name."""\n'
    )
    data = {"name": "plugin", "duration": 0.05, "controller": {"type": "my_ctrl:Mine"}}
    (folder / "p.yaml").write_text(yaml.safe_dump(data))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ANAT_MJ_PLUGIN_PATH")}
    out = tmp_path / "run"
    code, err, _, _ = anat_mj(
        ["run", str(folder / "p.yaml"), "--out", str(out), "--no-rerun"], tmp_path, env
    )
    assert code == 0, err
    assert (out / "summary.json").exists()


def test_missing_plugin_says_where_it_looked(tmp_path):
    data = {"name": "plugin", "duration": 0.05, "controller": {"type": "nowhere_ctrl:Mine"}}
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(data))
    refused(
        tmp_path,
        ["run", "p.yaml"],
        "controller.type: cannot import module 'nowhere_ctrl'",
        f"looked next to the scenario ({tmp_path.resolve()})",
        "then on the Python path",
    )


# In-process checks of the same machinery (faster; the bar above is for the CLI).


def test_allow_stale_calibration_runs_with_a_warning(tmp_path, capsys):
    from anat_mj.cli.main import main

    path = with_calibration(tmp_path, short_example(**{"sensors.noise_std": 0.001}))
    argv = ["run", str(path), "--out", str(tmp_path / "run"), "--no-rerun"]
    assert main([*argv, "--allow-stale-calibration"]) == 0
    err = capsys.readouterr().err
    assert "anat-mj: warning:" in err and "STALE (allowed)" in err, err


def test_calibration_without_fingerprint_is_a_warning(tmp_path, capsys):
    from anat_mj.cli.main import main

    path = with_calibration(tmp_path, short_example())
    cal = tmp_path / "sensor_bias.calibration.json"
    doc = json.loads(cal.read_text())
    del doc["fingerprint"]
    cal.write_text(json.dumps(doc))
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--no-rerun"]) == 0
    assert "has no fingerprint" in capsys.readouterr().err


def test_defaults_and_whole_numbers_do_not_change_the_fingerprint():
    from anat_mj.config.fingerprint import fingerprint
    from anat_mj.loop.validate import parse_scenario

    def fp(**changes: object) -> str:
        data = short_example(**changes)
        data["fdi"]["detector"]["threshold"] = 0.1
        del data["fdi"]["detector"]["calibration"]
        return fingerprint(parse_scenario(data))["sha256"]

    base = fp()
    assert fp(timestep=0.001, seed=7, duration=0.5) == base
    assert fp(**{"controller.kp": [2000, 5.8, 5.8, 5.8, 5.8]}) == base
    assert fp(**{"fdi.detector.persistence": 0.1}) == base
    assert fp(**{"fdi.detector.startup": 0.5}) != base
    assert fp(**{"model_error.mass": 0.1}) != base


def test_sweep_axis_over_a_calibrated_base_is_a_warning(tmp_path, capsys):
    from anat_mj.cli.main import main

    with_calibration(tmp_path, short_example())
    sweep = tmp_path / "sw.yaml"
    sweep.write_text("base: s.yaml\ngrid:\n  sensors.noise_std: [0.0001, 0.001]\n")
    assert main(["sweep", str(sweep), "--dry-run"]) == 0
    err = capsys.readouterr().err
    assert err.count("anat-mj: warning:") == 1 and "which the sweep sets or sweeps" in err, err


def test_sweep_over_a_stale_base_is_refused(tmp_path, capsys):
    from anat_mj.cli.main import main

    with_calibration(tmp_path, short_example(**{"model_error.mass": 0.2}))
    sweep = tmp_path / "sw.yaml"
    sweep.write_text("base: s.yaml\ngrid:\n  sensors.noise_std: [0.0001, 0.001]\n")
    assert main(["sweep", str(sweep), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "is stale" in err and "model_error.mass" in err, err


def test_progress_bar_shows_an_eta_only_after_a_while():
    import io

    from anat_mj.cli.common import ProgressBar, progress_bar

    quiet = ProgressBar("x", io.StringIO(), after=60.0)
    quiet(500, 1000)
    quiet.close()
    assert quiet.stream.getvalue() == ""
    bar = ProgressBar("x", io.StringIO(), after=0.0)
    bar(500, 1000)
    bar.close()
    assert "50%" in bar.stream.getvalue() and "ETA" in bar.stream.getvalue()
    assert progress_bar("x") is None  # stderr is not a terminal under pytest
