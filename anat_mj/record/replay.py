"""Open recorded runs in the rerun viewer: ``anat-mj replay RUN_DIR_OR_RRD...``.

Each run was written with its own recording id and a recording name
(``"<scenario> seed <seed>"``), so several runs open as separate recordings in one
viewer, listed side by side in its recordings panel, all under the ``anat-mj``
application and its default blueprint.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import signal
import subprocess
import sys
import threading
from collections.abc import Sequence
from pathlib import Path

from anat_mj.errors import AnatError
from anat_mj.record.files import RECORDING, SUMMARY

__all__ = [
    "ReplayError",
    "newest_run",
    "replay",
    "rerun_executable",
    "resolve",
    "viewer_command",
    "web_url",
]

#: Ports of the web viewer (HTTP) and of its gRPC proxy when none is given.
DEFAULT_WEB_PORT, DEFAULT_GRPC_PORT = 9090, 9876


class ReplayError(AnatError, ValueError):
    """A run directory without ``run.rrd``, a missing file, or no viewer to run."""


def newest_run(path: Path) -> Path:
    """``runs/<name>`` (the folder of a scenario's runs) → its newest run folder; any
    other path as it is. Run folders are named by UTC time, so the newest sorts last."""
    if not path.is_dir() or (path / SUMMARY).exists():
        return path
    runs = sorted(p for p in path.iterdir() if p.is_dir() and (p / SUMMARY).exists())
    return runs[-1] if runs else path


def resolve(path: Path) -> Path:
    """The ``.rrd`` of a run directory, or the ``.rrd`` file itself.

    Raises:
        ReplayError: Nothing there, or a directory without ``run.rrd``.
    """
    path = newest_run(Path(path))
    if path.is_dir():
        rrd = path / RECORDING
        if not rrd.is_file():
            raise ReplayError(
                f"{path}: expected a run directory with {RECORDING} (was the run made with "
                "--no-rerun?), found none"
            )
        return rrd
    if not path.is_file():
        raise ReplayError(f"{path}: expected a run directory or a .rrd file, found nothing")
    if path.suffix != ".rrd":
        raise ReplayError(f"{path}: expected a .rrd file, got a {path.suffix or 'plain'} file")
    return path


def rerun_executable() -> str:
    """The native ``rerun`` binary that rerun-sdk ships, else a ``rerun`` CLI next to
    this interpreter or on PATH.

    The ``rerun`` script that pip puts in ``bin/`` is a Python wrapper that starts the
    binary as its own child: ending the wrapper (``terminate()``, a SIGTERM) leaves the
    viewer running, serving and using CPU. Starting the binary itself means that
    ending the process ends the viewer.
    """
    spec = importlib.util.find_spec("rerun_cli")
    if spec is not None and spec.origin:
        suffix = ".exe" if sys.platform.startswith("win") else ""
        native = Path(spec.origin).with_name("rerun" + suffix)
        if native.is_file() and os.access(native, os.X_OK):
            return str(native)
    local = Path(sys.executable).with_name("rerun")
    found = str(local) if local.is_file() else shutil.which("rerun")
    if not found:
        raise ReplayError("rerun: expected the rerun CLI (from rerun-sdk) on PATH, found none")
    return found


def viewer_command(rrds: Sequence[Path], web: bool = False, port: int | None = None) -> list[str]:
    """The ``rerun`` command line that opens these recordings.

    Args:
        rrds: Resolved ``.rrd`` files.
        web: Serve the web viewer on localhost instead of opening the native one.
        port: Web viewer HTTP port (``--web``), or the native viewer's port.
    """
    cmd = [rerun_executable()]
    if web:
        http = DEFAULT_WEB_PORT if port is None else port
        cmd += ["--serve-web", "--bind", "127.0.0.1", "--web-viewer-port", str(http)]
        cmd += ["--port", str(DEFAULT_GRPC_PORT if port is None else port + 1)]
    elif port is not None:
        cmd += ["--port", str(port)]
    return cmd + [str(p) for p in rrds]


def web_url(port: int | None = None) -> str:
    """Where the served web viewer shows the recordings (``--web``)."""
    http = DEFAULT_WEB_PORT if port is None else port
    grpc = DEFAULT_GRPC_PORT if port is None else port + 1
    return f"http://127.0.0.1:{http}?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy"


def replay(paths: Sequence[Path], web: bool = False, port: int | None = None) -> int:
    """Open runs in the rerun viewer and wait for it to close.

    Args:
        paths: Run directories (their ``run.rrd``) or ``.rrd`` files.
        web: Serve the web viewer on 127.0.0.1 (``port``, default 9090; gRPC on
            ``port + 1``, default 9876) instead of the native viewer.
        port: See ``web``.

    Returns:
        The viewer's exit status (0 after a normal close or Ctrl-C).

    Raises:
        ReplayError: A path without a recording, a port out of range, or no ``rerun``
            CLI.
    """
    if not paths:
        raise ReplayError("replay: expected at least one run directory or .rrd, got none")
    highest = 65534 if web else 65535  # the web viewer's gRPC proxy takes port + 1
    if port is not None and not 1 <= port <= highest:
        raise ReplayError(f"--port: expected a port in 1..{highest}, got {port}")
    rrds = [resolve(Path(p)) for p in paths]
    cmd = viewer_command(rrds, web=web, port=port)
    if web:
        print(f"serving the web viewer at {web_url(port)} (Ctrl-C to stop)", file=sys.stderr)
    return _run_viewer(cmd)


def _run_viewer(cmd: list[str]) -> int:
    """Run the viewer until it exits; 0 after Ctrl-C. A SIGTERM to this process ends
    the viewer too (else it would outlive us, still serving) and exits with 143."""
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _exit_on_sigterm) if main else None
    viewer = None
    interrupted = False
    try:
        viewer = subprocess.Popen(cmd, env={**os.environ})
        while True:
            try:
                code = viewer.wait()
                return 0 if interrupted else code
            except KeyboardInterrupt:  # the viewer got the same SIGINT: let it close
                interrupted = True
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)
        if viewer is not None and viewer.poll() is None:
            viewer.terminate()
            try:
                viewer.wait(timeout=5)
            except subprocess.TimeoutExpired:
                viewer.kill()
                viewer.wait()


def _exit_on_sigterm(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)
