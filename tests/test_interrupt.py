"""Interruptions lose nothing (issue 27): SIGINT or SIGTERM stops a run at its next
control tick, the run so far is kept (written where a directory was asked for) with
status ``interrupted``, the CLI exits 130 with one line and no traceback, and the
Python API raises KeyboardInterrupt.

The CLI and ``anat_mj.run`` are driven as a user drives them, in a child process that
gets a real signal; the loop's own stop is pinned in process, to the tick."""

from __future__ import annotations

import json
import os
import re
import select
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml
from rerun.chunk import RrdReader

import anat_mj
from anat_mj.cli.main import EXIT_INTERRUPTED, main
from anat_mj.loop.interrupt import RunInterrupted
from anat_mj.loop.runner import run_scenario, run_to_directory

REPO = Path(__file__).resolve().parent.parent
EXAMPLE = REPO / "scenarios" / "examples" / "sensor_bias.yaml"
ENV = {**os.environ, "PYTHONPATH": str(REPO)}
#: The longest a child may take [s] before the test kills it (and fails).
CHILD_LIMIT_S = 60.0
#: Summary keys that differ between an interrupted run and the same run cut short by
#: its duration: the status and its message, the wall-clock figures.
STOP_KEYS = {"status", "error", "interrupted_at", "wall_time", "realtime_factor"}

#: A 60 s run that costs about 3 s (a three-joint arm, no observer), with a fault
#: before 40 % of it and the recording on (the scenario's default).
CHEAP = {
    "name": "cheap",
    "robot": {"model": "anat3_planar"},
    "duration": 60.0,
    "seed": 1,
    "reference": {"type": "sine", "amplitude": {"q2": 0.3}, "frequency": 0.2},
    "faults": [
        {"id": "bias_q2", "target": "sensor", "joint": "q2", "type": "bias",
         "magnitude": 0.05, "onset": 10.0},
    ],
    "controller": {"type": "pd", "kp": [2000.0, 5.8, 5.8], "kd": [400.0, 4.2, 4.2]},
}  # fmt: skip

#: A child's Ctrl-C as at a terminal: a shell starts a background job (a CI's pytest,
#: say) with SIGINT ignored, which its children inherit, and the run keeps an ignored
#: signal ignored (anat_mj.loop.interrupt).
_AS_AT_A_TERMINAL = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "

#: ``anat-mj ARGS`` in the child, its progress bar drawn on the (piped) stderr from
#: the first call, as a terminal shows it after 2 s: the test signals at a percentage.
_CLI_CHILD = (
    f"{_AS_AT_A_TERMINAL}import sys; import anat_mj.cli.common as common, anat_mj.cli.main as cli; "
    "cli.progress_bar = lambda label: common.ProgressBar(label, after=0.0); "
    "sys.argv[0] = 'anat-mj'; sys.exit(cli.main(sys.argv[1:]))"
)


def _write_cheap(tmp_path: Path) -> Path:
    path = tmp_path / "cheap.yaml"
    path.write_text(yaml.safe_dump(CHEAP, sort_keys=False))
    return path


def _percent(text: str) -> int | None:
    """The last percentage the progress bar drew, or None."""
    shown = re.findall(r"\] +(\d+)% ", text)
    return int(shown[-1]) if shown else None


def run_cli_and_signal(args: list[str], cwd: Path, sig: int, at_percent: int):
    """``anat-mj ARGS`` in a child; ``sig`` once its progress bar shows ``at_percent``.

    Returns
    -------
    (exit code, stderr, percentage shown when the signal went)
    """
    child = subprocess.Popen(
        [sys.executable, "-c", _CLI_CHILD, *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=ENV,
    )
    assert child.stderr is not None
    err, sent, deadline = b"", None, time.monotonic() + CHILD_LIMIT_S
    try:
        while time.monotonic() < deadline:
            ready, _, _ = select.select([child.stderr], [], [], 0.01)
            chunk = os.read(child.stderr.fileno(), 65536) if ready else b""
            if ready and not chunk:
                break  # the child closed stderr: it ended
            err += chunk
            shown = _percent(err.decode("utf-8", "replace"))
            if sent is None and shown is not None and shown >= at_percent:
                child.send_signal(sig)
                sent = shown
        code = child.wait(timeout=max(deadline - time.monotonic(), 1.0))
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    return code, err.decode("utf-8", "replace"), sent


def _lines(err: str) -> list[str]:
    """stderr's lines, the progress bar's redraws split off."""
    return [line.strip() for line in re.split(r"[\r\n]", err) if line.strip()]


def _rrd_end(rrd: Path, joint: str) -> tuple[float, str]:
    """The last time [s] of a joint's signals in run.rrd, and the run's end event."""
    last, ended = -1.0, ""
    for chunk in RrdReader(rrd).stream().to_chunks():
        if chunk.is_static:
            continue
        rb = chunk.to_record_batch()
        if chunk.entity_path == f"/joints/{joint}/signals":
            last = max(last, rb.column("sim_time").cast("int64").to_numpy().max() * 1e-9)
        if chunk.entity_path == "/events/decisions":
            texts = [t[0] for t in rb.column("TextLog:text").to_pylist()]
            ended = next((t for t in texts if t.startswith("run ended")), ended)
    return last, ended


def check_partial_directory(out: Path, status: str = "interrupted") -> dict:
    """A readable run directory that ends at the tick the summary says it reached."""
    summary = json.loads((out / "summary.json").read_text())
    table = pq.read_table(out / "timeseries.parquet")
    t = table.column("t").to_numpy()
    period = 0.001  # CHEAP's and the example's control period [s]
    assert summary["status"] == status
    reached = summary["interrupted_at"]
    assert summary["steps"] == len(t) == table.num_rows and 0 < len(t) < 60000
    assert summary["sim_time"] == reached == len(t) * period
    assert t[-1] == (len(t) - 1) * period  # the last tick recorded, one period before
    assert t[-1] == pytest.approx(reached - period, abs=1e-12)
    np.testing.assert_array_equal(t, np.arange(len(t)) * period)
    last, ended = _rrd_end(out / "run.rrd", "q2")
    assert last == pytest.approx(t[-1], abs=1e-9) and ended == f"run ended: status {status}"
    return summary


def _tracking_rmse(out: Path, joint: str, settling: float) -> float:
    """RMSE of q_ref − q after the settling time, from the parquet (docs/metrics.md)."""
    table = pq.read_table(out / "timeseries.parquet")
    t = table.column("t").to_numpy()
    e = table.column(f"qref.{joint}").to_numpy() - table.column(f"q.{joint}").to_numpy()
    return float(np.sqrt(np.mean(e[t >= settling] ** 2)))


# ----------------------------------------------------------------- the CLI, a child
def test_sigint_at_40_percent_keeps_the_run_so_far(tmp_path):
    scenario = _write_cheap(tmp_path)
    code, err, shown = run_cli_and_signal(
        ["run", str(scenario), "--out", "out"], tmp_path, signal.SIGINT, 40
    )
    print(f"SIGINT at {shown} %: exit {code}\n{err[-400:]}")  # for the report
    assert code == EXIT_INTERRUPTED == 130, err
    assert "Traceback" not in err, err
    summary = check_partial_directory(tmp_path / "out")
    reached = summary["interrupted_at"]
    assert 0.40 <= reached / 60.0 < 0.9, reached  # at the tick after the 40 % signal
    stopped = [line for line in _lines(err) if line.startswith("anat-mj: interrupted")]
    assert (
        stopped
        == _lines(err)[-1:]
        == [
            f"anat-mj: interrupted by SIGINT at t = {reached:.6g} s of 60 s; "
            "wrote out (status interrupted)"
        ]
    ), err
    assert summary["error"] == f"interrupted by SIGINT at t = {reached:.6g} s of 60 s"
    # the metrics are the rows that ran: the fault at 10 s, its onset and post-fault RMSE
    assert summary["faults"][0]["onset"] == 10.0
    assert summary["tracking_rmse"]["q2"] == pytest.approx(
        _tracking_rmse(tmp_path / "out", "q2", 2.0), rel=1e-12
    )
    assert summary["metrics"]["bias_q2"]["detected"] is False  # no observer in CHEAP


def test_sigterm_stops_the_run_as_ctrl_c_does(tmp_path):
    scenario = _write_cheap(tmp_path)
    code, err, _ = run_cli_and_signal(
        ["run", str(scenario), "--out", "out"], tmp_path, signal.SIGTERM, 20
    )
    assert code == 130, err
    assert "Traceback" not in err, err
    summary = check_partial_directory(tmp_path / "out")
    assert _lines(err)[-1].startswith("anat-mj: interrupted by SIGTERM at t = "), err
    assert summary["error"].startswith("interrupted by SIGTERM")
    assert 0.20 <= summary["interrupted_at"] / 60.0 < 0.9


# ------------------------------------------------------------ the Python API, a child
_API_CHILD = """
import json, os, signal, sys, threading, time
import anat_mj

signal.signal(signal.SIGINT, signal.default_int_handler)  # as at a terminal

def ctrl_c_once_running():
    # the loop has started once its stop handler is in place; then Ctrl-C a bit later
    while signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        time.sleep(0.002)
    time.sleep(0.3)
    os.kill(os.getpid(), signal.SIGINT)

report = {}
for key, record in (("memory", False), ("directory", sys.argv[2])):
    threading.Thread(target=ctrl_c_once_running, daemon=True).start()
    try:
        anat_mj.run(sys.argv[1], record=record)
        report[key] = "returned"
    except KeyboardInterrupt as exc:
        r = exc.result
        report[key] = {
            "type": type(exc).__name__, "signum": exc.signum, "status": r.status,
            "steps": r.summary.steps, "rows": len(r.t), "last_t": float(r.t[-1]),
            "run_dir": None if r.run_dir is None else str(r.run_dir),
            "restored": signal.getsignal(signal.SIGINT) is signal.default_int_handler,
        }
print(json.dumps(report))
"""


def test_the_api_raises_keyboard_interrupt_after_the_partial_write(tmp_path):
    scenario = _write_cheap(tmp_path)
    out = subprocess.run(
        [sys.executable, "-c", _API_CHILD, str(scenario), "partial"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=ENV,
        timeout=CHILD_LIMIT_S,
    )
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    for key in ("memory", "directory"):
        got = report[key]
        assert got != "returned", key
        assert got["type"] == "RunInterrupted" and got["signum"] == signal.SIGINT
        assert got["status"] == "interrupted" and got["restored"]
        assert 0 < got["steps"] == got["rows"] < 60000
        assert got["last_t"] == (got["rows"] - 1) * 0.001
    assert report["memory"]["run_dir"] is None and not (tmp_path / "runs").exists()
    assert report["directory"]["run_dir"] == "partial"
    summary = check_partial_directory(tmp_path / "partial")
    assert summary["steps"] == report["directory"]["steps"]


# ------------------------------------------------------ the loop's stop, to the tick
@pytest.fixture
def python_sigint():
    """SIGINT and SIGTERM as a Python program at a terminal starts with them (the test
    process may have inherited an ignored SIGINT), restored afterwards."""
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    signal.signal(signal.SIGINT, before[0])
    signal.signal(signal.SIGTERM, before[1])


def _signal_at(tick: int, sig: int = signal.SIGINT):
    """A progress callback that sends ``sig`` to this process at ``tick`` (a multiple of
    1000), once the run's own handler is in place (else it fails the test rather than
    interrupting the test session)."""

    def progress(done: int, total: int) -> None:
        if done == tick:
            assert signal.getsignal(sig) not in (signal.default_int_handler, signal.SIG_DFL)
            os.kill(os.getpid(), sig)

    return progress


def test_the_loop_stops_at_the_tick_after_the_signal_with_the_rows_of_a_shorter_run(
    tmp_path, python_sigint
):
    scenario = anat_mj.load(EXAMPLE, overrides={"duration": 60.0})
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt) as info:
        run_to_directory(scenario, tmp_path / "run", progress=_signal_at(6000))
    stopped = info.value
    assert isinstance(stopped, RunInterrupted) and stopped.signal == "SIGINT"
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    partial = stopped.result
    assert partial.summary.steps == 6000 and partial.status == "interrupted"
    assert partial.run_dir == tmp_path / "run"
    # the same run cut at 6 s by its duration: the same rows, bit for bit, and the same
    # summary (the fault at 5 s detected and isolated) but for the status
    short = run_scenario(anat_mj.load(EXAMPLE, overrides={"duration": 6.0}))
    assert short.columns.keys() == partial.columns.keys()
    for name, values in short.columns.items():
        np.testing.assert_array_equal(partial.columns[name], values, err_msg=name)
    cut = {k: v for k, v in partial.summary.items() if k not in STOP_KEYS}
    assert cut == {k: v for k, v in short.summary.items() if k not in STOP_KEYS}
    assert short.summary.fault("bias_q3").isolation_correct
    on_disk = pq.read_table(tmp_path / "run" / "timeseries.parquet")
    for name in ("t", "q.q3", "alarm.stw_tosmo.gos.q3", "fault.bias_q3"):
        np.testing.assert_array_equal(on_disk.column(name).to_numpy(), short.columns[name])
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["interrupted_at"] == 6.0
    assert str(stopped) == (
        f"interrupted by SIGINT at t = 6 s of 60 s; wrote {tmp_path / 'run'} (status interrupted)"
    )


def test_a_run_that_is_not_interrupted_keeps_the_handlers_and_its_summary_keys(
    python_sigint,
):
    scenario = anat_mj.load(_cheap_mapping(duration=1.5))
    seen = []
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    result = run_scenario(scenario, progress=lambda done, total: seen.append(
        (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
    ))  # fmt: skip
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert seen and all(h[0] is h[1] and h[0] not in before for h in seen)  # the flag's
    assert result.status == "ok" and "interrupted_at" not in result.summary
    assert result.summary["error"] is None


def test_a_program_that_ignores_or_handles_the_signals_keeps_its_handling():
    scenario = anat_mj.load(_cheap_mapping(duration=1.5))
    own = []

    def mine(signum, frame):
        own.append(signum)

    before = signal.signal(signal.SIGINT, signal.SIG_IGN), signal.signal(signal.SIGTERM, mine)
    try:
        seen = []
        run_scenario(scenario, progress=lambda done, total: seen.append(
            (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM))
        ))  # fmt: skip
        assert seen and set(seen) == {(signal.SIG_IGN, mine)}
    finally:
        signal.signal(signal.SIGINT, before[0])
        signal.signal(signal.SIGTERM, before[1])


def test_a_run_in_another_thread_installs_nothing_and_runs_out():
    scenario = anat_mj.load(_cheap_mapping(duration=1.5))
    results = []
    thread = threading.Thread(target=lambda: results.append(run_scenario(scenario)))
    thread.start()
    thread.join()
    assert results and results[0].status == "ok" and results[0].summary.steps == 1500


def _cheap_mapping(**changes: object) -> dict:
    return {**CHEAP, **changes, "faults": [{**CHEAP["faults"][0], "onset": 1.0}]}


# ---------------------------------------------- the CLI's Ctrl-C at any other phase
def _raise_interrupt(*args, **kwargs):
    raise KeyboardInterrupt


@pytest.mark.parametrize(
    ("argv", "target"),
    [
        (["run", str(EXAMPLE)], "anat_mj.loop.validate.load_scenario"),  # loading
        (["run", str(EXAMPLE)], "anat_mj.loop.runner.native_line"),  # before the loop
        (["model"], "anat_mj.model.to_xml"),
        (["plot", "nowhere"], "anat_mj.record.replay.newest_run"),
        (["calibrate", str(EXAMPLE)], "anat_mj.analysis.calibrate.calibrate"),
        (["run", str(EXAMPLE)], "anat_mj.analysis.compare.add_parsers"),  # the parser
    ],
)
def test_ctrl_c_at_any_phase_exits_130_with_one_line(argv, target, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(tmp_path)  # nothing may be written: the test's folder shows it
    module, name = target.rsplit(".", 1)
    monkeypatch.setattr(f"{module}.{name}", _raise_interrupt)
    assert main(argv) == 130
    captured = capsys.readouterr()
    assert captured.err == "anat-mj: interrupted\n" and captured.out == ""
    assert list(tmp_path.iterdir()) == []
