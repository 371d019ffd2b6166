"""``anat-mj sweep`` on a runaway or interrupted sweep (issue 27): the run count
before expansion (``count_runs`` equals the expansion's length), the ``--max-runs``
refusal, and Ctrl-C (a real SIGINT to the child's process group) in each phase: exit
130, one line, no traceback; a sweep stopped while running resumes to the rows of an
uninterrupted one."""

from __future__ import annotations

import contextlib
import fcntl
import math
import os
import pty
import select
import signal
import struct
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest
import yaml

from anat_mj.sweeps.results import read_journal, read_results
from anat_mj.sweeps.spec import (
    _combinations,
    _identity,
    _replicate_seeds,
    _resolve,
    count_runs,
    expand,
    load_sweep,
    max_runs,
    parse_sweep,
    quick_count,
    run_id_of,
)

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios" / "sweeps").glob("*.yaml"))
EXAMPLE = ROOT / "scenarios" / "examples" / "sensor_bias.yaml"
#: A scenario mapping that fits every synthetic axis below (expansion only).
BASE = {"duration": 1.0, "seed": 0, "faults": [{"joint": "q2", "magnitude": 0.1}]}


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_count_runs_equals_the_expansion_of_every_shipped_sweep(path):
    sweep = load_sweep(path)
    n = len(expand(sweep)[0])
    assert quick_count(sweep) == n  # counted, not expanded
    assert count_runs(sweep) == n


SYNTHETIC = {
    "grid with repeated values": {"grid": {"duration": [1.0, 2.0, 1.0], "seed": [3, 4]}},
    "grid x zip x seeds": {
        "grid": {"faults[0].joint": ["q1", "q2", "q3"]},
        "zip": {"duration": [1.0, 2.0, 1.0], "faults[0].magnitude": [0.1, 0.2, 0.1]},
        "seeds": 3,
    },
    "1 and 1.0 and true are different values": {"grid": {"duration": [1, 1.0, True]}},
    "random choice repeats itself": {
        "random": {"count": 25, "faults[0].joint": {"choice": ["q1", "q2"]}},
        "grid": {"duration": [1.0, 2.0]},
    },
    "random integers and uniform": {
        "random": {
            "count": 30,
            "faults[0].magnitude": {"integers": [1, 3]},
            "duration": {"uniform": [1.0, 2.0]},
        },
        "seeds": [5, 6, 5],
    },
    "seed list with a repeat": {"seeds": [1, 2, 2, 7], "grid": {"duration": [1.0, 2.0]}},
    "set and a new key": {"set": {"output.rerun": False}, "grid": {"fdi.observer.type": ["a"]}},
}


@pytest.mark.parametrize("extra", SYNTHETIC.values(), ids=SYNTHETIC.keys())
def test_count_runs_equals_the_expansion_of_synthetic_sweeps(extra):
    sweep = parse_sweep({"base": BASE, **extra}, "s.yaml", ROOT)
    n = len(expand(sweep)[0])
    assert quick_count(sweep) == n
    assert count_runs(sweep) == n <= max_runs(sweep)


def test_overlapping_key_paths_are_counted_by_expanding():
    # faults[0].joint writes inside faults[0]'s values: only the resolved scenarios
    # show that two of the four points are the same run
    extra = {
        "grid": {
            "faults[0]": [{"joint": "q1", "magnitude": 0.1}, {"joint": "q2", "magnitude": 0.1}],
            "faults[0].joint": ["q3", "q4"],
        }
    }
    sweep = parse_sweep({"base": BASE, **extra}, "s.yaml", ROOT)
    assert quick_count(sweep) is None
    assert count_runs(sweep) == len(expand(sweep)[0]) == 2 < max_runs(sweep) == 4


def test_bases_that_resolve_alike_are_counted_once_with_their_seeds(tmp_path):
    # b0 and b1 differ only in a key the grid overwrites, and in their seed: their
    # replicate seeds overlap (0, 1 and 1, 2); b2 differs for good
    for name, data in {
        "b0.yaml": {**BASE, "duration": 5.0},
        "b1.yaml": {**BASE, "seed": 1},
        "b2.yaml": {**BASE, "faults": [{"joint": "q5", "magnitude": 0.1}]},
    }.items():
        (tmp_path / name).write_text(yaml.safe_dump(data))
    data = {"base": ["b0.yaml", "b1.yaml", "b2.yaml", "b0.yaml"], "seeds": 2}
    sweep = parse_sweep({**data, "grid": {"duration": [1.0, 2.0]}}, "s.yaml", tmp_path)
    assert count_runs(sweep) == len(expand(sweep)[0]) == 2 * (3 + 2)


def _deep_copy_expansion(sweep) -> list[tuple[str, dict]]:
    """(run id, scenario) of every run as expand made them before it shared the
    unswept parts of the scenarios: a deep copy of the base per point."""
    points, seen, named = [], set(), {}
    for b, values in _combinations(sweep):
        mapping = _resolve(sweep, b, values)
        for seed in _replicate_seeds(sweep, mapping):
            scenario = {**mapping, "seed": seed}
            rid = run_id_of(_identity(scenario, sweep.root, named), seed)
            if rid not in seen:
                seen.add(rid)
                points.append((rid, scenario))
    return points


#: ci_small.yaml's run ids (the file read by its absolute path) as they were before
#: expand shared scenario parts: they name the run directories and the resume journal.
CI_SMALL_IDS = [
    "2d1da6ce40ee172c", "c4c4d13b49609433", "3020d401e3fd2ef0", "c8f7e63cd870065a",
    "f5c5f6cd69dc0937", "6a3eb89b42e5633f", "47e00a4fca3bb08f", "ba0143ec395a31c0",
]  # fmt: skip


def test_run_ids_are_those_of_the_deep_copy_expansion():
    points = expand(load_sweep(ROOT / "scenarios" / "sweeps" / "ci_small.yaml"))[0]
    assert [p.run_id for p in points] == CI_SMALL_IDS
    # the parts no axis writes are shared, not copied per point (the speed-up) ...
    assert points[0].scenario["controller"] is points[7].scenario["controller"]
    # ... and the written ones are the point's own
    assert points[0].scenario["faults"][0] is not points[7].scenario["faults"][0]
    for path in SHIPPED:
        sweep = load_sweep(path)
        expected = _deep_copy_expansion(sweep)
        got = [(p.run_id, p.scenario) for p in expand(sweep)[0]]
        assert got == expected, path.name
        assert [list(s) for _, s in got] == [list(s) for _, s in expected]  # key order too


ALIASED = """
base:
  duration: 1.0
  faults:
    - &fault {joint: q2, magnitude: 0.1}
    - *fault
grid:
  faults[0].joint: [q3, q4]
  output.rerun: [false]
  sensors.noise_std: [0.0, 0.001]
"""


def test_a_yaml_alias_is_written_through_as_before(tmp_path):
    # faults[0] and faults[1] are one mapping: a write through one shows in both, as a
    # deep copy of the whole base keeps it
    sweep = parse_sweep(yaml.safe_load(ALIASED), "s.yaml", tmp_path)
    points = expand(sweep)[0]
    assert [(p.run_id, p.scenario) for p in points] == _deep_copy_expansion(sweep)
    assert points[0].scenario["faults"][1]["joint"] == "q3"
    # the points share no written part: one point's scenario is not another's
    assert points[0].scenario["faults"][0] is not points[2].scenario["faults"][0]
    assert len({p.run_id for p in points}) == len(points) == 4


@pytest.mark.parametrize("extra", SYNTHETIC.values(), ids=SYNTHETIC.keys())
def test_synthetic_sweeps_expand_as_the_deep_copy_did(extra):
    sweep = parse_sweep({"base": BASE, **extra}, "s.yaml", ROOT)
    points = expand(sweep)[0]
    assert [(p.run_id, p.scenario) for p in points] == _deep_copy_expansion(sweep)
    assert BASE == {"duration": 1.0, "seed": 0, "faults": [{"joint": "q2", "magnitude": 0.1}]}


def test_a_key_path_that_does_not_fit_still_names_its_section():
    sweep = parse_sweep({"base": BASE, "grid": {"faults[3].joint": ["q1"]}}, "s.yaml", ROOT)
    with pytest.raises(Exception, match=r"s\.yaml: grid\.faults\[3\]\.joint: .*out of range"):
        expand(sweep)


# --- the CLI, in a child process as a user runs it --------------------------------


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT)}


def _terminal() -> tuple[int, int]:
    """A pseudo-terminal 100 columns wide: (our end, the child's end)."""
    main, child_end = pty.openpty()
    fcntl.ioctl(child_end, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    return main, child_end


class _Sweep:
    """``anat-mj sweep ARGS`` at a terminal (its stderr a pseudo-terminal), in its own
    process group: a Ctrl-C goes to the whole group, as a terminal sends it."""

    def __init__(self, args: list[str], cwd: Path) -> None:
        self.main, child_end = _terminal()
        self.child = subprocess.Popen(
            [sys.executable, "-m", "anat_mj.cli", "sweep", *args],
            cwd=cwd, env=_env(), stdout=subprocess.DEVNULL, stderr=child_end,
            start_new_session=True,
        )  # fmt: skip
        os.close(child_end)
        self.text = ""

    def _read(self, timeout: float) -> bool:
        """Append what the child wrote within ``timeout`` [s]; False at its end."""
        if not select.select([self.main], [], [], timeout)[0]:
            return True
        try:
            chunk = os.read(self.main, 4096)
        except OSError:  # EIO: the child closed its end
            return False
        self.text += chunk.decode("utf-8", "replace")
        return bool(chunk)

    def wait_for(self, done, limit: float = 30.0) -> None:
        """Read on (the child must not block on a full terminal) until ``done()``."""
        deadline = time.monotonic() + limit
        while not done():
            if not self._read(0.05) or time.monotonic() > deadline:
                self.child.kill()
                pytest.fail(f"gave up waiting; stderr so far: {self.text!r}")

    def ctrl_c(self) -> tuple[int, str]:
        """SIGINT to the group; the exit code and the whole of stderr."""
        os.killpg(self.child.pid, signal.SIGINT)
        deadline = time.monotonic() + 30
        while self._read(0.1) and time.monotonic() < deadline:
            pass
        os.close(self.main)
        return self.child.wait(timeout=30), self.text


def _million(tmp_path: Path) -> Path:
    grid = {
        "faults[0].magnitude": [round(0.001 * (i + 1), 6) for i in range(100)],
        "faults[0].onset": [0.1 * (i + 1) for i in range(10)],
        "fdi.detector.startup": [0.01 * (i + 1) for i in range(10)],
        "output.settling_time": [0.1 * (i + 1) for i in range(10)],
        "sensors.noise_std": [0.001 * i for i in range(10)],
    }
    path = tmp_path / "million.yaml"
    path.write_text(yaml.safe_dump({"name": "million", "base": str(EXAMPLE), "grid": grid}))
    assert math.prod(len(v) for v in grid.values()) == 10**6
    return path


def test_a_million_run_sweep_is_refused_in_seconds_with_its_count(tmp_path):
    path = _million(tmp_path)
    t0 = time.monotonic()
    child = subprocess.run(
        [sys.executable, "-m", "anat_mj.cli", "sweep", str(path), "--out", str(tmp_path / "o")],
        env=_env(), capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    seconds = time.monotonic() - t0
    assert child.returncode == 2, child.stderr
    assert seconds < 5, seconds
    assert "Traceback" not in child.stderr
    assert "expands to 1000000 runs, more than --max-runs 100000" in child.stderr
    assert len(child.stderr.splitlines()) == 1  # off a terminal: the error alone
    assert not (tmp_path / "o").exists()


def test_max_runs_2000000_accepts_it_and_ctrl_c_while_expanding_exits_130(tmp_path):
    t0 = time.monotonic()
    sweep = _Sweep([str(_million(tmp_path)), "--max-runs", "2000000", "--dry-run"], tmp_path)
    sweep.wait_for(lambda: "million.yaml: 1000000 runs\r\n" in sweep.text)
    assert time.monotonic() - t0 < 5  # the count comes first, in about a second
    sweep.wait_for(lambda: "expanding:" in sweep.text)  # its bar: about 50 s to go
    code, err = sweep.ctrl_c()
    assert code == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.count("anat-mj: interrupted while expanding the sweep: nothing ran") == 1, err


def _tiny(tmp_path: Path, runs: dict) -> Path:
    """A ci_small.yaml-like sweep of short runs, in ``tmp_path``."""
    data = {
        "name": "tiny",
        "base": str(EXAMPLE),
        "set": {
            "duration": 0.6,
            "faults[0].onset": 0.3,
            "fdi.detector.startup": 0.1,
            "output.settling_time": 0.1,
            "output.rerun": False,
        },
        **runs,
    }
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_ctrl_c_while_validating_exits_130_and_writes_nothing(tmp_path):
    # 3000 distinct scenarios take about 25 s to validate, their expansion 0.5 s
    magnitudes = [round(0.001 + 1e-5 * i, 8) for i in range(3000)]
    path = _tiny(tmp_path, {"grid": {"faults[0].magnitude": magnitudes}})
    sweep = _Sweep([str(path), "--out", str(tmp_path / "o")], tmp_path)
    sweep.wait_for(lambda: "validating:" in sweep.text)
    code, err = sweep.ctrl_c()
    assert code == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert err.count("anat-mj: interrupted while validating the runs: nothing ran") == 1, err
    assert not (tmp_path / "o").exists()


def test_progress_bars_over_expansion_and_validation_on_a_terminal(tmp_path):
    path = _tiny(tmp_path, {"grid": {"faults[0].joint": ["q2", "q3"]}})
    main, child_end = _terminal()  # stderr a terminal, as a user's
    child = subprocess.Popen(
        [sys.executable, "-m", "anat_mj.cli", "sweep", str(path), "--dry-run"],
        cwd=tmp_path, env=_env(), stdout=subprocess.DEVNULL, stderr=child_end,
    )  # fmt: skip
    os.close(child_end)
    text = b""
    with contextlib.suppress(OSError):  # EIO once the child has closed its end
        while chunk := os.read(main, 4096):
            text += chunk
    os.close(main)
    assert child.wait(timeout=60) == 0
    err = text.decode("utf-8", "replace")
    count = err.index("tiny.yaml: 2 runs")
    assert count < err.index("expanding: ") < err.index("validating: "), err
    assert "0/2 [00:00<?, ?point/s]" in err and "0/2 [00:00<?, ?run/s]" in err, err
    assert "validated in" in err


#: Columns that differ between two runs of the same sweep: wall-clock figures.
_CLOCK = ("wall_time", "realtime_factor", "attempts")


def _rows(out: Path) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in _CLOCK} for r in read_results(out)]


def test_ctrl_c_while_running_exits_130_and_resume_gives_the_uninterrupted_rows(tmp_path):
    path = _tiny(tmp_path, {"grid": {"faults[0].joint": ["q2", "q3"]}, "seeds": 2})
    out = tmp_path / "o"
    common = ["-j", "1", "--batch", "1", "--out", str(out)]
    sweep = _Sweep([str(path), *common], tmp_path)
    sweep.wait_for(lambda: read_journal(out / "results.jsonl"))  # the first row is in
    code, err = sweep.ctrl_c()
    assert code == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    line = f"anat-mj: interrupted while running: finished rows are in {out}; --resume continues"
    assert err.count(line) == 1, err
    assert 1 <= len(read_journal(out / "results.jsonl")) < 4

    resumed = subprocess.run(
        [sys.executable, "-m", "anat_mj.cli", "sweep", str(path), *common, "--resume"],
        env=_env(), capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert resumed.returncode == 0, resumed.stderr
    again = subprocess.run(
        [sys.executable, "-m", "anat_mj.cli", "sweep", str(path), "-j", "1", "--batch", "1",
         "--out", str(tmp_path / "ref")],
        env=_env(), capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert again.returncode == 0, again.stderr
    rows, reference = _rows(out), _rows(tmp_path / "ref")
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    assert rows == reference
