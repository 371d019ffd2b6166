"""Small C libraries of anat-mj, compiled on first use with the system C compiler.

The plant's MuJoCo hooks (``plant/native_hooks.c``), the pointer capture below
(``native/native_pointers.c``) and the lockstep batch's nominal-model evaluations use it.
Each is compiled once per source and MuJoCo version against the headers in the mujoco
wheel (and, where it calls MuJoCo, linked to the wheel's ``libmujoco``), with ``$CC``,
else ``cc``, else ``gcc``, into ``$ANAT_MJ_CACHE`` (default
``$XDG_CACHE_HOME/anat-mj``, else ``~/.cache/anat-mj``). Without ``-ffp-contract`` a
compiler may fuse a·b + c into one rounding; it is off, so the C arithmetic rounds as
numpy's does. ``ANAT_MJ_NATIVE=0`` turns every library off: the Python paths give the
same results, only slower.

C code gets the ``mjModel*`` and ``mjData*`` of a model and data from
:func:`mujoco_pointers`, which asks MuJoCo itself (no private attribute of the bindings).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile
from collections.abc import Iterable
from pathlib import Path

import mujoco

__all__ = [
    "WorldPointers",
    "cache_dir",
    "compiler",
    "enabled",
    "load_checked",
    "load_library",
    "mujoco_pointers",
    "world_pointers",
]

#: Loaded libraries and why the others are not, by source path.
_loaded: dict[Path, ctypes.CDLL | str] = {}


def enabled() -> bool:
    """False when ``ANAT_MJ_NATIVE=0`` turns the C libraries off."""
    return os.environ.get("ANAT_MJ_NATIVE", "1") != "0"


def cache_dir() -> Path:
    """Where the libraries are built and kept."""
    root = os.environ.get("ANAT_MJ_CACHE")
    if root:
        return Path(root)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "anat-mj"


#: The compiler found, or why there is none, by the $CC it was looked up for.
_compilers: dict[str | None, tuple[str | None, str]] = {}


def compiler() -> tuple[str | None, str]:
    """The C compiler the libraries are built with, or None and why there is none.

    ``$CC``, else ``cc``, else ``gcc`` on the PATH; found only if ``<it> --version``
    runs and exits 0 (so ``CC=false`` means no compiler).

    Returns:
        (path, "") or (None, a one-line reason naming what was looked for).
    """
    env = os.environ.get("CC") or None
    if env not in _compilers:
        if env is not None:
            cc, name = shutil.which(env), f"$CC={env}"
            missing = f"no C compiler: {env} not found ($CC)"
        else:
            cc, name = shutil.which("cc") or shutil.which("gcc"), "cc"
            missing = "no C compiler: neither cc nor gcc on the PATH (install gcc or set $CC)"
        why = missing if cc is None else ""
        if cc is not None:
            try:
                proc = subprocess.run(
                    [cc, "--version"], capture_output=True, text=True, timeout=30, check=False
                )
                ok = proc.returncode == 0
            except (OSError, subprocess.TimeoutExpired):
                ok = False
            if not ok:
                why, cc = f"no C compiler: {name} ({cc}) does not run `--version`", None
        _compilers[env] = (cc, why)
    return _compilers[env]


def _build(source: Path, link_mujoco: bool) -> Path:
    wheel = Path(mujoco.__file__).parent
    include = wheel / "include"
    libs = sorted(wheel.glob("libmujoco.so*"))
    key = hashlib.sha256(
        source.read_bytes() + mujoco.__version__.encode() + str(wheel).encode()
    ).hexdigest()[:16]
    target = cache_dir() / f"{source.stem}-{key}.so"
    if target.exists():
        return target
    cc, why = compiler()
    if cc is None:
        raise OSError(why)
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


def load_checked(
    source: Path, mirror: str, **sizes: tuple[str, type[ctypes.Structure]]
) -> ctypes.CDLL | str:
    """:func:`load_library` of ``source`` linked to MuJoCo, or why there is none, also
    ``"<file>: the <C names> layout differs from <mirror>'s"`` where a function of the
    library named by a key of ``sizes`` does not return its (C name, ctypes mirror)'s size."""
    lib = load_library(source, link_mujoco=True)
    if isinstance(lib, str):
        return lib
    if any(getattr(lib, f)() != ctypes.sizeof(t) for f, (_, t) in sizes.items()):
        names = " or ".join(name for name, _ in sizes.values())
        return f"{source.name}: the {names} layout differs from {mirror}'s"
    return lib


class WorldPointers(ctypes.Structure):
    """The C ``World`` of native_eval.c and native_step.c: an mjModel* and its mjData*."""

    _fields_ = [("m", ctypes.c_void_p), ("d", ctypes.c_void_p)]


def world_pointers(pairs: Iterable[tuple[mujoco.MjModel, mujoco.MjData]]) -> ctypes.Array:
    """A C array of :class:`WorldPointers` of (model, data) pairs (OSError: as
    :func:`mujoco_pointers`)."""
    pairs = list(pairs)
    worlds = (WorldPointers * len(pairs))()
    for entry, (m, d) in zip(worlds, pairs, strict=True):
        entry.m, entry.d = mujoco_pointers(m, d)
    return worlds


_POINTERS = Path(__file__).with_name("native_pointers.c")
_CAPTURE_T = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)
#: The capture library's entry points, once loaded.
_capture: dict[str, object] = {}
#: What mj_passive writes (and mujoco_pointers restores).
_PASSIVE_OUT = (
    "qfrc_spring", "qfrc_damper", "qfrc_gravcomp", "qfrc_fluid", "qfrc_adhesion", "qfrc_passive",
    "plugin_state",
)  # fmt: skip
_SPRING_DAMPER = int(mujoco.mjtDisableBit.mjDSBL_SPRING) | int(mujoco.mjtDisableBit.mjDSBL_DAMPER)


def mujoco_pointers(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, int]:
    """The addresses of the ``mjModel`` and ``mjData`` behind ``model`` and ``data``, for C
    code that calls MuJoCo on them or compares them with the ones its callbacks get.

    MuJoCo passes (m, d) to every callback; the bindings have no public accessor. So a
    C function of ``native_pointers.c`` is installed as ``mjcb_passive`` for one
    ``mj_passive(model, data)`` and records the two pointers; then the previous
    ``mjcb_passive`` and every array ``mj_passive`` writes (the passive forces and
    ``plugin_state``) are put back, as are the model's spring and damper disable flags,
    which are cleared for the call (``mj_passive`` skips the callback when both are
    set). ``data`` need not be current: nothing is read from what ``mj_passive``
    computes. Any model works, with or without a ``user`` sensor or actuator. It costs
    about 17 µs (anat5): call it once per model and data (the addresses are fixed for an
    object's life), not per step. Like the callbacks it swaps, it is process-global:
    not for two threads at once.

    Raises:
        OSError: The capture library is not built (``ANAT_MJ_NATIVE=0``, no compiler:
            the reason), or MuJoCo made no callback.
    """
    if not _capture:
        lib = load_library(_POINTERS)
        if isinstance(lib, str):
            raise OSError(f"mujoco_pointers: {lib}")
        for name in ("anat_captured_model", "anat_captured_data"):
            getattr(lib, name).restype = ctypes.c_void_p
        _capture.update(
            lib=lib, fn=_CAPTURE_T(ctypes.cast(lib.anat_capture, ctypes.c_void_p).value)
        )
    lib = _capture["lib"]
    prev = mujoco.get_mjcb_passive()
    flags = model.opt.disableflags
    saved = [(getattr(data, f), getattr(data, f).copy()) for f in _PASSIVE_OUT]
    lib.anat_capture_clear()  # type: ignore[attr-defined]
    try:
        model.opt.disableflags = flags & ~_SPRING_DAMPER
        mujoco.set_mjcb_passive(_capture["fn"])
        mujoco.mj_passive(model, data)
    finally:
        mujoco.set_mjcb_passive(prev)
        model.opt.disableflags = flags
        for live, copy in saved:
            live[...] = copy
    m = lib.anat_captured_model()  # type: ignore[attr-defined]
    d = lib.anat_captured_data()  # type: ignore[attr-defined]
    if not m or not d:
        raise OSError("mujoco_pointers: MuJoCo made no mjcb_passive call")
    return int(m), int(d)
