"""Small C libraries of anat-mj, compiled on first use with the system C compiler.

Two libraries use it: the plant's MuJoCo hooks (``plant/native_hooks.c``) and the
lockstep batch's nominal-model evaluations (``loop/stacked/native_dynamics.c``). Each
is compiled once per source and MuJoCo version against the headers in the mujoco wheel
(and, where it calls MuJoCo, linked to the wheel's ``libmujoco``), with ``$CC``, else
``cc``, into ``$ANAT_MJ_CACHE`` (default ``~/.cache/anat-mj``). Without ``-ffp-contract``
a compiler may fuse a·b + c into one rounding; it is off, so the C arithmetic rounds as
numpy's does. ``ANAT_MJ_NATIVE=0`` turns every library off: the Python paths give the
same results, only slower.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import mujoco

__all__ = ["enabled", "load_library", "mujoco_pointers"]

#: Loaded libraries and why the others are not, by source path.
_loaded: dict[Path, ctypes.CDLL | str] = {}


def enabled() -> bool:
    """False when ``ANAT_MJ_NATIVE=0`` turns the C libraries off."""
    return os.environ.get("ANAT_MJ_NATIVE", "1") != "0"


def _cache_dir() -> Path:
    root = os.environ.get("ANAT_MJ_CACHE")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "anat-mj"


def _build(source: Path, link_mujoco: bool) -> Path:
    wheel = Path(mujoco.__file__).parent
    include = wheel / "include"
    libs = sorted(wheel.glob("libmujoco.so*"))
    key = hashlib.sha256(
        source.read_bytes() + mujoco.__version__.encode() + str(wheel).encode()
    ).hexdigest()[:16]
    target = _cache_dir() / f"{source.stem}-{key}.so"
    if target.exists():
        return target
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise OSError("no C compiler (set $CC or install cc)")
    cmd = [cc, "-O2", "-shared", "-fPIC", "-ffp-contract=off", f"-I{include}", str(source)]
    if link_mujoco:
        if not libs:
            raise OSError(f"no libmujoco in {wheel}")
        cmd += [str(libs[0]), f"-Wl,-rpath,{wheel}"]
    target.parent.mkdir(parents=True, exist_ok=True)
    # Built beside the target and renamed: workers that build at once never load half a file.
    fd, tmp = tempfile.mkstemp(suffix=".so", dir=target.parent)
    os.close(fd)
    try:
        proc = subprocess.run([*cmd, "-o", tmp, "-lm"], capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise OSError(f"{cc} failed: {proc.stderr.strip()[:500]}")
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return target


def load_library(source: Path, link_mujoco: bool = False) -> ctypes.CDLL | str:
    """The library built from ``source`` (once per process), or why there is none.

    Args:
        source: The C file.
        link_mujoco: Whether it calls MuJoCo's API (then linked to the wheel's library,
            the one the mujoco module has loaded).

    Returns:
        The loaded library, or a one-line reason (``"ANAT_MJ_NATIVE=0"``, a compiler
        error) when it is off or failed to build.
    """
    if not enabled():
        return "ANAT_MJ_NATIVE=0"
    if source not in _loaded:
        try:
            _loaded[source] = ctypes.CDLL(str(_build(source, link_mujoco)))
        except OSError as exc:
            _loaded[source] = str(exc)
    return _loaded[source]


def mujoco_pointers(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, int]:
    """The addresses of ``model``'s mjModel and ``data``'s mjData, for a C library of
    this package that calls MuJoCo on them (they must outlive its use)."""
    return model._address, data._address
