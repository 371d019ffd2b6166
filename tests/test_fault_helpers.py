"""Shared helpers (no tests here) for the plant and fault tests: run a plant, collect
its truth, and the profiles straight from their definitions."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from anat_mj.faults import FaultSpec
from anat_mj.model import build
from anat_mj.plant import EncoderConfig, Plant

DT = 0.001
CLEAN = EncoderConfig(noise_std=0.0, resolution=0.0)
Q0 = np.array([0.9, 0.3, -0.2, 0.1, 0.05])

_MODELS: dict[str, object] = {}


def anat5():
    """The 5-joint arm (built once per test session, never modified: plants copy it)."""
    if "anat5" not in _MODELS:
        _MODELS["anat5"] = build(trunk=4, wrist=False)
    return _MODELS["anat5"]


def command(k: int) -> np.ndarray:
    """A varied, in-limit command [N, N·m] at step k."""
    s = math.sin(0.05 * k)
    return np.array([280.0 + 20.0 * s, 8.0 + s, 3.0 + 2.0 * s, 1.0 - s, 0.5 * s])


@dataclass
class Run:
    t: np.ndarray  # (K+1,) times, index 0 = reset
    y: np.ndarray  # (K+1, n)
    q: np.ndarray
    qd: np.ndarray
    tau_cmd: np.ndarray  # (K+1, n); row k = command of the step ending at t[k]
    tau_act: np.ndarray
    beta: np.ndarray  # (K+1, n_faults) at t[k]
    extra: list


def run(
    faults: Sequence[FaultSpec],
    steps: int,
    encoder: EncoderConfig = CLEAN,
    seed: int = 7,
    cmd: Callable[[int], np.ndarray] = command,
    probe: Callable[[Plant], object] | None = None,
    model=None,
    q0: np.ndarray = Q0,
) -> Run:
    """Run ``steps`` control steps and collect every truth column (and ``probe(plant)``)."""
    model = anat5() if model is None else model
    with Plant(model, faults, encoder, rng=np.random.default_rng(seed)) as plant:
        n, nf = plant.n, len(plant.fault_ids)
        cols = {k: np.zeros((steps + 1, n)) for k in ("y", "q", "qd", "tau_cmd", "tau_act")}
        t, beta, extra = np.zeros(steps + 1), np.zeros((steps + 1, nf)), []

        def grab(i: int, y: np.ndarray) -> None:
            tr = plant.truth
            t[i], beta[i] = tr.t, tr.beta
            cols["y"][i], cols["q"][i], cols["qd"][i] = y, tr.q, tr.qd
            cols["tau_cmd"][i], cols["tau_act"][i] = tr.tau_cmd, tr.tau_act
            if probe is not None:
                extra.append(probe(plant))

        grab(0, plant.reset(q0[:n]))
        for k in range(steps):
            grab(k + 1, plant.step(cmd(k)[:n]))
    return Run(t, beta=beta, extra=extra, **cols)


def beta_ref(spec: FaultSpec, t: np.ndarray) -> np.ndarray:
    """β(t) straight from the definitions (abrupt, incipient eq. 4.7, ramp)."""
    s = t - spec.onset
    on = (s > -1e-9) & ((t < spec.end - 1e-9) if spec.end is not None else True)
    s = np.maximum(s, 0.0)
    if spec.profile == "abrupt":
        shape = np.ones_like(t)
    elif spec.profile == "incipient":
        shape = 1.0 - np.exp(-spec.rate * s)
    elif spec.profile == "ramp":
        shape = np.minimum(1.0, s / spec.ramp_time)
    else:
        raise ValueError(spec.profile)
    return np.where(on, shape, 0.0)
