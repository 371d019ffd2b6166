"""anat_mj.record.replay: resolving run directories and the viewer command line."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path

import pytest
from ports import free_port_pair, listening, wait_port

from anat_mj.errors import AnatError
from anat_mj.record.replay import ReplayError, replay, resolve, viewer_command, web_url


def test_run_dir_resolves_to_its_rrd(tmp_path):
    (tmp_path / "run.rrd").write_bytes(b"")
    assert resolve(tmp_path) == tmp_path / "run.rrd"
    assert resolve(tmp_path / "run.rrd") == tmp_path / "run.rrd"


def test_missing_rrd_is_a_clear_error(tmp_path):
    with pytest.raises(ReplayError, match=r"run\.rrd") as err:
        resolve(tmp_path)
    assert isinstance(err.value, AnatError)
    with pytest.raises(ReplayError, match="found nothing"):
        replay([tmp_path / "nope"])
    (tmp_path / "x.txt").write_text("")
    with pytest.raises(ReplayError, match=r"expected a \.rrd"):
        resolve(tmp_path / "x.txt")


def test_several_runs_open_in_one_viewer(tmp_path):
    rrds = [tmp_path / "a.rrd", tmp_path / "b.rrd"]
    cmd = viewer_command(rrds)
    assert Path(cmd[0]).name == "rerun" and cmd[-2:] == [str(p) for p in rrds]


def test_web_serves_on_localhost():
    cmd = viewer_command([Path("r.rrd")], web=True, port=9100)
    assert (
        cmd[1:9]
        == [
            "--serve-web",
            "--bind",
            "127.0.0.1",
            "--web-viewer-port",
            "9100",
            "--port",
            "9101",
            "r.rrd",
        ][:8]
    )
    assert "127.0.0.1:9100" in web_url(9100) and "9101" in web_url(9100)


def test_replay_runs_the_viewer(tmp_path, monkeypatch):
    (tmp_path / "run.rrd").write_bytes(b"")
    seen = {}

    def fake_run_viewer(cmd):
        seen["cmd"] = cmd
        return 0

    monkeypatch.setattr("anat_mj.record.replay._run_viewer", fake_run_viewer)
    assert replay([tmp_path]) == 0
    assert seen["cmd"][-1] == str(tmp_path / "run.rrd")


def test_ending_the_web_viewer_ends_the_server():
    """Terminating the viewer process stops the server: nothing is left listening
    (pip's ``bin/rerun`` wrapper, terminated, leaves its native child serving and
    spinning a core, which slowed every later test and benchmark)."""
    port = free_port_pair()
    env = {**os.environ, "RERUN_ANALYTICS": "off"}
    cmd = viewer_command([], web=True, port=port)
    server = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_port(port)
    finally:
        server.terminate()
        server.wait(timeout=10)
    end = time.monotonic() + 5.0
    while listening(port) and time.monotonic() < end:
        time.sleep(0.1)
    assert not listening(port) and not listening(port + 1), f"{cmd[0]} left a server"


def test_sigterm_to_replay_ends_the_viewer(tmp_path):
    """``anat-mj replay --web`` ended by SIGTERM (a job scheduler, ``kill``) passes it
    on: the viewer does not outlive it."""
    import signal
    import sys

    from synthetic_run import synthetic_run

    from anat_mj.model import build
    from anat_mj.record.rerun import write_recording

    model = build(trunk=4, wrist=False)
    run = synthetic_run(model, duration=0.2)
    rrd = write_recording(tmp_path, model, run.columns, run.summary, run.scenario_yaml)
    port = free_port_pair()
    env = {**os.environ, "RERUN_ANALYTICS": "off"}
    argv = [sys.executable, "-m", "anat_mj.cli", "replay", str(rrd), "--web", "--port", str(port)]
    replay = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_port(port)
        replay.send_signal(signal.SIGTERM)
        assert replay.wait(timeout=10) == 128 + signal.SIGTERM
    finally:
        if replay.poll() is None:
            replay.kill()
    end = time.monotonic() + 5.0
    while listening(port) and time.monotonic() < end:
        time.sleep(0.1)
    assert not listening(port), "the viewer outlived anat-mj replay"
