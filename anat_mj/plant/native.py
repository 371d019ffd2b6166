"""The plant's sensor and actuator callbacks in C (``native_hooks.c``), built on first use.

A Python callback called from inside ``mj_step`` costs several times what the same
code costs outside it (the interpreter's caches are cold after the engine's work):
on the ch4 FTC plant the Python encoder and fault callbacks made one physics step
about 4× a raw ``mj_step``. The C hooks do the per-step arithmetic inside MuJoCo, with
MuJoCo's ``mjcb_*`` hooks as before, and leave to Python everything that draws a random
number or evaluates a profile: before each physics step the plant *prepares* the
step (the encoder's noise row and bias walk, each sensor fault's β, draw and lag,
each faulted actuator's gain and bias at the step's time and command), and the hooks
read it. The readings and forces are bit-identical to the Python callbacks'
(``tests/test_native_hooks.py`` checks every fault type under every profile).

The library is built by :func:`anat_mj.native.compiled.load_library`. Without a compiler, or
with ``ANAT_MJ_NATIVE=0``, plants use the Python callbacks: the results are the same,
only slower. :func:`native_status` says which and why.

The C ``World`` and the enums are declared once, in ``native_hooks.c``; the library
reports their layout (:func:`c_layout`), and the mirrors here are checked against it when
it loads and in ``tests/test_native_hooks.py``. A world's ``mjModel*`` / ``mjData*`` come
from :func:`anat_mj.native.compiled.mujoco_pointers` (MuJoCo's own callbacks, no private
attribute of the bindings).
"""

from __future__ import annotations

import ctypes
import math
from itertools import zip_longest
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from anat_mj.native.compiled import cache_dir, load_library, mujoco_pointers

if TYPE_CHECKING:
    from anat_mj.faults.actuator import ActuatorChannel
    from anat_mj.faults.sensor import SensorFault
    from anat_mj.plant.encoders import Encoders

__all__ = [
    "NativeWorld",
    "c_layout",
    "callbacks_line",
    "layout_mismatches",
    "native_hooks",
    "native_status",
]

_SOURCE = Path(__file__).with_name("native_hooks.c")
#: The fault kinds, in the order of the C enum.
_KINDS = ("bias", "scale", "stuck", "constant", "noise", "garbage", "delay")
#: Columns of a sensor-fault row (the C enum F_*).
F_KIND, F_INDEX, F_M, F_BETA, F_DRAW, F_STARTED, F_HOLD, F_HAS_HOLD, F_LAG, F_K0 = range(10)
FAULT_COLS = 10
#: Entries of the control array (the C enum C_*).
C_ROW, C_K, C_HAS_NOISE, C_HAS_WALK, C_QUANT_ANY, C_QUANT_ALL = range(6)
CONTROL_LEN = 6

_SENSOR_T = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int)
_ACT_T = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int)


class _World(ctypes.Structure):
    """The C ``World``: one plant's model, data and the arrays its hooks read."""

    _fields_ = [
        ("m", ctypes.c_void_p),
        ("d", ctypes.c_void_p),
        ("n", ctypes.c_int),
        ("adr", ctypes.c_int),
        ("nfault", ctypes.c_int),
        ("control", ctypes.c_void_p),
        ("noise", ctypes.c_void_p),
        ("walk", ctypes.c_void_p),
        ("res", ctypes.c_void_p),
        ("mask", ctypes.c_void_p),
        ("faults", ctypes.c_void_p),
        ("rings", ctypes.c_void_p),
        ("ring_size", ctypes.c_void_p),
        ("gain", ctypes.c_void_p),
        ("bias", ctypes.c_void_p),
    ]


class _Hooks:
    """The loaded library and its three hooks as ctypes function pointers."""

    def __init__(self, lib: ctypes.CDLL) -> None:
        self.lib = lib
        lib.anat_register.argtypes = [ctypes.POINTER(_World)]
        lib.anat_register.restype = ctypes.c_int
        lib.anat_unregister.argtypes = [ctypes.c_void_p]
        lib.anat_unregister.restype = None
        wrong = layout_mismatches(c_layout(lib))
        if wrong:
            raise OSError(f"native_hooks: the Python mirrors differ from the C layout: {wrong}")
        self.sensor = _SENSOR_T(ctypes.cast(lib.anat_sensor, ctypes.c_void_p).value)
        self.gain = _ACT_T(ctypes.cast(lib.anat_gain, ctypes.c_void_p).value)
        self.bias = _ACT_T(ctypes.cast(lib.anat_bias, ctypes.c_void_p).value)


def c_layout(lib: ctypes.CDLL) -> dict[str, object]:
    """The layouts ``native_hooks.c`` declares, as the library reports them.

    Returns:
        ``{"world": [(name, offset, size), ...] in declaration order, "world_size": int,
        "constants": {name: value}}`` (sizes and offsets in bytes).
    """
    lib.anat_field_name.restype = lib.anat_constant_name.restype = ctypes.c_char_p
    lib.anat_field_offset.restype = lib.anat_field_size.restype = ctypes.c_longlong
    lib.anat_constant_value.restype = ctypes.c_longlong
    fields = [
        (lib.anat_field_name(i).decode(), lib.anat_field_offset(i), lib.anat_field_size(i))
        for i in range(lib.anat_field_count())
    ]
    constants = {
        lib.anat_constant_name(i).decode(): lib.anat_constant_value(i)
        for i in range(lib.anat_constant_count())
    }
    return {"world": fields, "world_size": lib.anat_world_size(), "constants": constants}


def python_layout(world: type[ctypes.Structure] = _World) -> dict[str, object]:
    """The same layouts as this module mirrors them (``world``: the ctypes mirror)."""
    fields = [
        (name, getattr(world, name).offset, getattr(world, name).size)
        for name, *_ in world._fields_
    ]
    constants = {kind.upper(): i for i, kind in enumerate(_KINDS)}
    constants.update(
        {name: value for name, value in globals().items() if name.startswith(("F_", "C_"))}
    )
    constants.update(FAULT_COLS=FAULT_COLS, CONTROL_LEN=CONTROL_LEN)
    return {"world": fields, "world_size": ctypes.sizeof(world), "constants": constants}


def layout_mismatches(c: dict[str, object], py: dict[str, object] | None = None) -> list[str]:
    """Where the Python mirrors (``py``, default :func:`python_layout`) differ from the C
    layout ``c`` (:func:`c_layout`): one line per difference, none when they agree."""
    py = python_layout() if py is None else py
    wrong = []
    for i, (cf, pf) in enumerate(zip_longest(c["world"], py["world"])):  # type: ignore[call-overload]
        if cf != pf:
            wrong.append(f"World field {i}: C (name, offset, size) {cf}, ctypes {pf}")
    if c["world_size"] != py["world_size"]:
        wrong.append(f"sizeof(World): C {c['world_size']}, ctypes {py['world_size']}")
    c_const, py_const = c["constants"], py["constants"]
    for name in sorted(set(c_const) | set(py_const)):  # type: ignore[arg-type]
        if c_const.get(name) != py_const.get(name):  # type: ignore[attr-defined]
            got = (c_const.get(name), py_const.get(name))  # type: ignore[attr-defined]
            wrong.append(f"{name}: C {got[0]}, Python {got[1]}")
    return wrong


_state: dict[str, object] = {"hooks": None}


def native_hooks() -> _Hooks | None:
    """The C hooks, built and loaded on first call; None when they are off or unavailable
    (see :func:`native_status`)."""
    lib = load_library(_SOURCE)
    if isinstance(lib, str):
        return None
    if _state["hooks"] is None:
        _state["hooks"] = _Hooks(lib)
    return _state["hooks"]  # type: ignore[return-value]


def native_status() -> str:
    """Which callbacks plants use (``native: …`` or ``python: <why>``), building the C
    hooks if they are not yet."""
    lib = load_library(_SOURCE)
    return f"python: {lib}" if isinstance(lib, str) else f"native: C hooks, built in {cache_dir()}"


def callbacks_line() -> str:
    """:func:`native_status` in one line for a user (``anat-mj run`` prints it once)."""
    status = native_status()
    if status.startswith("native"):
        return f"plant callbacks in C ({status.split(': ', 1)[1]})"
    why = status.split(": ", 1)[1]
    return f"plant callbacks in Python ({why}): the same results as the C hooks, slower"


def _ptr(a: np.ndarray) -> int:
    return int(a.ctypes.data)


class NativeWorld:
    """One plant's registration with the C hooks, and the per-step preparation.

    Args:
        model, data: The plant's private MjModel and MjData.
        adr: Index of the first encoder in ``sensordata``.
        encoders: The plant's encoder model (its noise block and walk are read in place).
        sensor_faults: The sensor faults, in definition order.
        channels: Faulted actuators: actuator id -> its channel.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        adr: int,
        encoders: Encoders,
        sensor_faults: list[SensorFault],
        channels: dict[int, ActuatorChannel],
    ) -> None:
        self._enc, self._faults, self._channels = encoders, sensor_faults, channels
        self._ctrl = data.ctrl
        n = encoders.walk.shape[0]
        self.control = np.zeros(CONTROL_LEN, dtype=np.int64)
        flags = (encoders.has_noise, encoders.has_walk, encoders.quant_any, encoders.quant_all)
        self.control[[C_HAS_NOISE, C_HAS_WALK, C_QUANT_ANY, C_QUANT_ALL]] = flags
        self._mask = encoders.quant_mask.astype(np.uint8)
        self.table = np.zeros((max(len(sensor_faults), 1), FAULT_COLS))
        for j, f in enumerate(sensor_faults):
            self.table[j, [F_KIND, F_INDEX, F_M]] = (_KINDS.index(f.kind), f.index, f.m)
        self._rings = [f.ring for f in sensor_faults]
        self._ring_ptrs = np.array([_ptr(r) for r in self._rings] or [0], dtype=np.uint64)
        self._ring_size = np.array([r.shape[0] for r in self._rings] or [1], dtype=np.int64)
        self.gain = model.actuator_gainprm[:, 0].copy()
        self.bias = np.zeros(model.nu)
        self._rows = [self.table[j] for j in range(len(sensor_faults))]
        self._model_address, data_address = mujoco_pointers(model, data)
        self._world = _World(
            self._model_address, data_address, n, adr, len(sensor_faults),
            _ptr(self.control), _ptr(encoders.noise_block), _ptr(encoders.walk),
            _ptr(encoders.res), _ptr(self._mask), _ptr(self.table), _ptr(self._ring_ptrs),
            _ptr(self._ring_size), _ptr(self.gain), _ptr(self.bias),
        )  # fmt: skip
        #: (t, until): the actuators' gain and bias were evaluated at t and hold still
        #: before until [s]; none yet
        self._steady = (math.inf, -math.inf)

    def register(self, hooks: _Hooks) -> None:
        """Hand this world to the C hooks (while its plant's with-block runs)."""
        if hooks.lib.anat_register(ctypes.byref(self._world)) < 0:
            raise OSError("native_hooks: too many worlds registered")

    def unregister(self, hooks: _Hooks) -> None:
        hooks.lib.anat_unregister(ctypes.c_void_p(self._model_address))

    def reset(self) -> None:
        """Forget the stuck faults' held readings and the actuators' last evaluation
        (the plant's reset)."""
        self.table[:, F_HOLD] = 0.0
        self.table[:, F_HAS_HOLD] = 0.0
        self._steady = (math.inf, -math.inf)

    def forget_steady(self) -> None:
        """Evaluate the actuators afresh at the next step (a fault's window moved)."""
        self._steady = (math.inf, -math.inf)

    def prepare_sensors(self, t: float, k: int) -> None:
        """What the sensor hook reads at time t [s], physics step k: the encoder row and
        each sensor fault's β, draw, lag and onset state, drawn in the Python order."""
        self._enc.prepare(k)
        control = self.control
        control[C_ROW] = self._enc.row
        control[C_K] = k
        for f, row in zip(self._faults, self._rows, strict=True):
            row[F_BETA] = f.prepare(t, k)
            row[F_DRAW] = f.draw
            row[F_STARTED] = f.started
            row[F_LAG] = f.lag
            row[F_K0] = f.k0 or 0  # None until a delay's first step

    def prepare_actuators(self, t: float) -> None:
        """Each faulted actuator's gain and bias at time t [s] for the command in ctrl.

        Where no channel can have changed since the last evaluation (t inside the
        interval its faults' profiles hold still, :meth:`ActuatorChannel.steady_until`,
        and not before it), the values in place are those and nothing is evaluated."""
        if self._steady[0] <= t < self._steady[1]:
            return
        ctrl = self._ctrl
        for act, ch in self._channels.items():
            c = float(ctrl[act])
            if ch.needs_gain:
                self.gain[act] = ch.gain(t, c)
            if ch.needs_bias:
                self.bias[act] = ch.bias(t, c)
        until = min((ch.steady_until(t) for ch in self._channels.values()), default=math.inf)
        self._steady = (t, until)
