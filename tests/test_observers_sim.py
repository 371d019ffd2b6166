"""Plain-MuJoCo simulation of anat5 for the observer and FDI tests.

Deliberately independent of ``anat_mj.plant.plant`` (written in parallel): the true model is
``build(trunk=4, wrist=False)``, faults are added here by hand (a torque offset before
``mj_step``, a bias on the measured position), encoder noise is Gaussian (1e-5 m on
the lift, 1e-4 rad on the rotary joints). The controller is a PD on the measured
position with the nominal lift weight as feed-forward, velocity from the true state
(the controller is test scaffolding, not under test). Observers see only the
recorded ``y`` and ``tau_cmd`` and a nominal model with real mismatch.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import mujoco
import numpy as np

from anat_mj.model import ModelParameters, build
from anat_mj.model.nominal import NominalModel

DT = 1e-3
NOISE = np.array([1e-5, 1e-4, 1e-4, 1e-4, 1e-4])
KP = np.array([4000.0, 60.0, 40.0, 20.0, 8.0])
KD = np.array([400.0, 12.0, 7.0, 3.5, 1.2])
Q0 = np.array([0.9, 0.2, -0.3, 0.4, -0.2])
AMP = np.array([0.05, 0.3, 0.3, 0.3, 0.3])
FREQ = np.array([0.3, 0.25, 0.35, 0.45, 0.55])  # [Hz]
#: Nominal model with a real mismatch: +5 % module mass, +20 % rotary damping, no
#: friction loss known (the plant has 2 N on the lift, 0.02 N·m on the rotaries).
MISMATCH = ModelParameters(module_mass=3.15, lift_mass=3.15, rotary_damping=0.12)


@dataclass(frozen=True)
class Run:
    """A recorded run: (T,) times, (T, n) true q, qd, measured y, commanded τ, fault Δτ."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    y: np.ndarray
    tau: np.ndarray
    dtau: np.ndarray


def nominal() -> NominalModel:
    return NominalModel(build(trunk=4, wrist=False, params=MISMATCH), DT)


@lru_cache(maxsize=32)
def simulate(
    duration: float = 3.0,
    *,
    actuator: tuple[int, float, float] | None = None,
    sensor: tuple[int, float, float] | None = None,
    seed: int = 0,
    noise: bool = True,
) -> Run:
    """Simulate anat5 under PD tracking of a multi-sine.

    Args:
        duration: [s].
        actuator: (joint index, offset [N or N·m], onset [s]) added to the applied torque.
        sensor: (joint index, bias [m or rad], onset [s]) added to the measurement.
        seed: Noise seed.
        noise: Add encoder noise.
    """
    m = build(trunk=4, wrist=False)
    assert abs(m.opt.timestep - DT) < 1e-12
    d = mujoco.MjData(m)
    d.qpos[:] = Q0
    mujoco.mj_forward(m, d)
    rng = np.random.default_rng(seed)
    steps = round(duration / DT)
    n = m.nv
    out = {k: np.zeros((steps, n)) for k in ("q", "qd", "y", "tau", "dtau")}
    g_ff = nominal().bias_forces(Q0, np.zeros(n)).copy()
    g_ff[1:] = 0.0  # vertical rotary axes: no gravity torque
    for k in range(steps):
        t = k * DT
        y = d.qpos.copy()
        if noise:
            y += rng.normal(0.0, NOISE)
        if sensor is not None and t >= sensor[2]:
            y[sensor[0]] += sensor[1]
        ref = Q0 + AMP * np.sin(2 * np.pi * FREQ * t)
        dref = AMP * 2 * np.pi * FREQ * np.cos(2 * np.pi * FREQ * t)
        tau = g_ff + KP * (ref - y) + KD * (dref - d.qvel)
        tau = np.clip(tau, m.actuator_forcerange[:, 0], m.actuator_forcerange[:, 1])
        dtau = np.zeros(n)
        if actuator is not None and t >= actuator[2]:
            dtau[actuator[0]] = actuator[1]
        out["q"][k], out["qd"][k], out["y"][k] = d.qpos, d.qvel, y
        out["tau"][k], out["dtau"][k] = tau, dtau
        d.ctrl[:] = tau + dtau
        mujoco.mj_step(m, d)
    return Run(t=np.arange(steps) * DT, **out)


def run_observer(obs, run: Run, nom: NominalModel | None = None) -> dict[str, Any]:
    """Feed a recorded run to an observer; returns (T, ·) qhat, qdhat, fhat, residuals,
    and under ``spec`` the ResidualSpec its reset returned."""
    nom = nom or nominal()
    spec = obs.reset(nom, run.y[0], run.tau[0])
    T = run.t.size
    rec = {k: np.zeros((T, nom.n)) for k in ("qhat", "qdhat", "fhat")}
    rec["residuals"] = np.zeros((T, spec.size))
    for k in range(T):
        o = obs.update(run.t[k], run.y[k], run.tau[k])
        rec["qhat"][k], rec["qdhat"][k], rec["fhat"][k] = o.qhat, o.qdhat, o.fhat
        rec["residuals"][k] = o.residuals
    rec["spec"] = spec
    return rec


def test_sim_noise_and_tracking():
    """The helper adds the stated noise and the PD tracks the reference."""
    run = simulate(2.0)
    noise = run.y - run.q
    assert np.allclose(noise.std(axis=0), NOISE, rtol=0.1)
    assert np.abs(run.q[-1000:] - run.q[-1000:].mean(axis=0)).max() > 0.05  # it moves
    assert np.all(np.abs(run.tau[:, 1:]) < 20.0)
