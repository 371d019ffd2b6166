"""The encoder model, applied inside ``mjcb_sensor`` before any sensor fault.

At MuJoCo's position stage the ``jointpos`` encoders already hold the true q. The
callback turns them, in place, into the healthy readings

    y_h = quantize(q + noise + bias_walk)

and the sensor faults (:mod:`anat_mj.faults.sensor`) then act on y_h. Everything random
is drawn once per physics step, keyed by the step index k = round(t / dt), so calling the
callback again at the same time (``mj_forward``) gives the same y.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from anat_mj.errors import ModelParameterError
from anat_mj.model.assemble import RESOLUTION_PREFIX

if TYPE_CHECKING:
    from anat_mj.plant.layout import ModelLayout

__all__ = ["NOISE_BLOCK", "EncoderConfig", "Encoders", "encoder_arrays"]


@dataclass(frozen=True)
class EncoderConfig:
    """The encoder model.

    Attributes:
        noise_std: White-noise std [m or rad], (n,) or scalar; None: each encoder's MJCF
            ``noise`` attribute.
        resolution: Quantization step [m or rad], (n,) or scalar; None: the numerics
            ``encoder_resolution_q<i>``; 0 disables quantization.
        bias_walk_std: Random-walk bias intensity [unit/√s] (gz-sensors' dynamic
            bias): Var b(t) = bias_walk_std²·t.
    """

    noise_std: np.ndarray | float | None = None
    resolution: np.ndarray | float | None = None
    bias_walk_std: np.ndarray | float = 0.0


#: Rows of noise drawn at a time (one row per physics step).
NOISE_BLOCK = 1024


class Encoders:
    """Gaussian noise, quantization and a random-walk bias for n encoders.

    Args:
        dt: Physics timestep [s].
        noise_std: (n,) white-noise std [m or rad].
        resolution: (n,) quantization step [m or rad]; 0 disables it per channel.
        walk_std: (n,) bias random-walk intensity [unit/√s]: Var b(t) = walk_std²·t.
        noise_rng: Stream for the white noise.
        walk_rng: Stream for the bias walk.
    """

    def __init__(
        self,
        dt: float,
        noise_std: np.ndarray,
        resolution: np.ndarray,
        walk_std: np.ndarray,
        noise_rng: np.random.Generator,
        walk_rng: np.random.Generator,
    ) -> None:
        n = noise_std.shape[0]
        self._std = noise_std.copy()
        self._walk_scale = walk_std * np.sqrt(dt)
        #: (n,) quantization step, 1 where a channel is not quantized.
        self.res = np.where(resolution > 0, resolution, 1.0)
        #: (n,) the quantized channels.
        self.quant_mask = resolution > 0
        self.quant_all = bool(self.quant_mask.all())
        self.quant_any = bool(self.quant_mask.any())
        self.has_noise = bool((noise_std > 0).any())
        self.has_walk = bool((walk_std > 0).any())
        self._noise_rng, self._walk_rng = noise_rng, walk_rng
        #: (NOISE_BLOCK, n) white noise, refilled in place.
        self.noise_block = np.zeros((NOISE_BLOCK, n))
        self._steps = np.zeros((NOISE_BLOCK, n))
        # Views made once: the per-step path only picks one.
        self._noise_rows = list(self.noise_block)
        self._step_rows = list(self._steps)
        self.walk = np.zeros(n)
        self._tmp = np.zeros(n)
        self._row = NOISE_BLOCK
        self._k = -1

    def reset(self) -> None:
        """Zero the bias walk; the random streams go on (a new plant replays)."""
        self.walk[:] = 0.0
        self._k = -1

    def refill(self) -> None:
        """Draw the next block of rows (white noise and walk steps) from the streams."""
        if self.has_noise:
            self._noise_rng.standard_normal(out=self.noise_block)
            self.noise_block *= self._std
        if self.has_walk:
            self._walk_rng.standard_normal(out=self._steps)
            self._steps *= self._walk_scale
        self._row = 0

    def _advance(self, k: int) -> None:
        if self._row == NOISE_BLOCK:
            self.refill()
        if self.has_walk and k > 0:
            self.walk += self._step_rows[self._row]
        self._noise_row = self._noise_rows[self._row]
        self._row += 1
        self._k = k

    def prepare(self, k: int) -> None:
        """Draw what step k needs (the C hooks then read :attr:`row` and :attr:`walk`)."""
        if k != self._k:
            self._advance(k)

    @property
    def row(self) -> int:
        """The row of :attr:`noise_block` the present step reads."""
        return self._row - 1

    def apply(self, k: int, y: np.ndarray) -> None:
        """Turn the true positions in ``y`` into healthy readings, in place, at step k."""
        if k != self._k:
            self._advance(k)
        if self.has_noise:
            y += self._noise_row
        if self.has_walk:
            y += self.walk
        if self.quant_any:
            tmp = self._tmp
            np.divide(y, self.res, out=tmp)
            np.rint(tmp, out=tmp)
            if self.quant_all:
                np.multiply(tmp, self.res, out=y)
            else:
                tmp *= self.res
                np.copyto(y, tmp, where=self.quant_mask)


def encoder_arrays(
    cfg: EncoderConfig, m: mujoco.MjModel, layout: ModelLayout
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(noise_std, resolution, bias_walk_std), each (n,), from the config and the model."""
    n = layout.n
    a0 = layout.sensor_adr0
    noise = m.sensor_noise[a0 : a0 + n].copy() if cfg.noise_std is None else cfg.noise_std
    if cfg.resolution is None:
        res = np.zeros(n)
        for i, q in enumerate(layout.joint_names):
            k = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, RESOLUTION_PREFIX + q)
            if k >= 0:
                res[i] = m.numeric_data[m.numeric_adr[k]]
    else:
        res = cfg.resolution
    out = []
    for name, value in (
        ("noise_std", noise),
        ("resolution", res),
        ("bias_walk_std", cfg.bias_walk_std),
    ):
        arr = np.asarray(value, dtype=float)
        arr = np.full(n, arr) if arr.ndim == 0 else arr
        if arr.shape != (n,) or not np.isfinite(arr).all() or (arr < 0).any():
            raise ModelParameterError(
                f"EncoderConfig.{name}: expected a scalar or {n} finite values >= 0, got {value!r}"
            )
        out.append(arr)
    return out[0], out[1], out[2]
