"""A learned detector (``learned``): logistic regression on windowed features of the
generalized-momentum residual, trained on a suite's train split (anat_mj.bench.train).

Per joint j and tick, from the momentum residual r_j [N or N·m] (its ``fhat``), the
features are exponential moving averages (EMA, time constants FAST and SLOW):

    φ_j = (EMA_fast(r_j), |EMA_fast(r_j)|, EMA_slow(|r_j|), EMA_fast(r_j²) − EMA_fast(r_j)²)

standardised with the training set's mean and scale, and the residual is the fault
probability p_j = σ(w_j · φ̃_j + b_j) of a logistic regression fitted per joint on the
train split's ticks (label: an actuator or friction fault on joint j is active). The
weights are a JSON file (no pickle, no scikit-learn at run time); inference is numpy
over the world axis. The signature is the identity: it isolates actuator faults.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from anat_mj.errors import ScenarioError
from anat_mj.model.nominal import NominalModel, NominalStack
from anat_mj.observers.momentum import MomentumObserver
from anat_mj.stages import Observer, ObserverOutput, ResidualSpec

__all__ = ["FAST", "FEATURES", "FORMAT", "SLOW", "FeatureState", "LearnedObserver"]

#: The weights file's format tag.
FORMAT = "anat-mj-learned-detector/1"
#: Time constants of the feature EMAs [s].
FAST, SLOW = 0.02, 0.2
FEATURES = ("ema_fast", "abs_ema_fast", "ema_slow_abs", "var_fast")


class FeatureState:
    """The EMAs of one (W, n) residual stream, advanced one tick at a time (the same
    recursion online and when the training set is built)."""

    def __init__(self, shape: tuple[int, ...], dt: float) -> None:
        self.a_fast = math.exp(-dt / FAST)
        self.a_slow = math.exp(-dt / SLOW)
        self.m1 = np.zeros(shape)
        self.m2 = np.zeros(shape)
        self.s1 = np.zeros(shape)
        self._scratch = np.zeros(shape)  # the per-tick path allocates nothing
        self.out = np.zeros((*shape, len(FEATURES)))

    def step(self, r: np.ndarray) -> np.ndarray:
        """Advance with r (W, n) [N or N·m]; the features (W, n, 4)."""
        af, as_, tmp, out = self.a_fast, self.a_slow, self._scratch, self.out
        self.m1 *= af
        np.multiply(1.0 - af, r, out=tmp)
        self.m1 += tmp
        self.m2 *= af
        tmp *= r  # ((1 − a) r) r
        self.m2 += tmp
        self.s1 *= as_
        np.abs(r, out=tmp)
        tmp *= 1.0 - as_
        self.s1 += tmp
        out[..., 0] = self.m1
        np.abs(self.m1, out=out[..., 1])
        out[..., 2] = self.s1
        np.multiply(self.m1, self.m1, out=tmp)
        np.subtract(self.m2, tmp, out=tmp)
        np.maximum(tmp, 0.0, out=out[..., 3])
        return out


def load_weights(path: str | Path, key: str) -> dict[str, Any]:
    """Read and check a weights file; ScenarioError naming ``key`` otherwise."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ScenarioError(f"{key}.model: cannot read {path}: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise ScenarioError(f"{key}.model: {path}: expected a {FORMAT} weights file")
    for field in ("mean", "scale", "weights", "bias", "momentum"):
        if field not in data:
            raise ScenarioError(f"{key}.model: {path}: missing {field!r}")
    return data


class LearnedObserver(Observer):
    """Logistic regression on windowed momentum-residual features (module docstring).

    Args:
        model: The weights file (JSON) written by ``python -m anat_mj.bench.train``.
    """

    name = "learned"
    isolates = "actuator"

    def __init__(self, *, model: str) -> None:
        if not isinstance(model, str):
            raise ScenarioError(f"learned.model: expected a file name, got {model!r}")
        self.model_path = model
        data = load_weights(model, "fdi.observer")
        self.inner = MomentumObserver(**data["momentum"])
        self.mean = np.asarray(data["mean"], float)
        self.scale = np.asarray(data["scale"], float)
        self.weights = np.asarray(data["weights"], float)
        self.bias = np.asarray(data["bias"], float)
        self.provenance = data.get("provenance", {})

    def reset(
        self, nominal: NominalStack | NominalModel, y0: np.ndarray, tau0: np.ndarray
    ) -> ResidualSpec:
        spec = self.inner.reset(nominal, y0, tau0)
        n = len(spec.names)
        if self.weights.shape != (n, len(FEATURES)):
            raise ScenarioError(
                f"fdi.observer: learned.model {self.model_path}: weights for "
                f"{self.weights.shape[0]} joints, the robot has {n}"
            )
        shape = np.shape(y0)
        self.features = FeatureState(shape, nominal.dt)
        self.p = np.zeros(shape)
        self._phi = np.zeros((*shape, len(FEATURES)))  # scratch of the standardised terms
        names = tuple(f"learned.tau{j + 1}" for j in range(n))
        return ResidualSpec(names, np.eye(n, dtype=bool), self.isolates)

    def update(self, t: float, y: np.ndarray, tau: np.ndarray) -> ObserverOutput:
        out = self.inner.update(t, y, tau)
        terms, z = self._phi, self.p
        np.subtract(self.features.step(out.fhat), self.mean, out=terms)
        terms /= self.scale
        terms *= self.weights
        terms.sum(axis=-1, out=z)
        z += self.bias
        np.negative(z, out=z)
        np.minimum(z, 700.0, out=z)
        np.exp(z, out=z)
        z += 1.0
        np.divide(1.0, z, out=z)
        return ObserverOutput(out.qhat, out.qdhat, out.fhat, self.p)

    def remap_sensor(
        self, world: int, joint: int, scale: float, shift: float, velocity: float | None = None
    ) -> bool:
        """Pass a sensor correction to the momentum observer underneath."""
        return self.inner.remap_sensor(world, joint, scale, shift, velocity)
