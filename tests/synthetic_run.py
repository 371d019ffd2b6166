"""A realistic synthetic run for the rerun recorder's tests and benchmark.

Plain MuJoCo, no stack: an ANAT arm tracks sinusoids under a PD loop at the model's
timestep (one control tick per ``mj_step``), an encoder bias fault is injected on one
joint, and the columns of the run-directory contract (DESIGN.md) are filled in
preallocated arrays. The estimate, fault estimate and residuals are cheap stand-ins
with the right shapes and magnitudes; only the recorder consumes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

#: Control-tick gains of the PD loop [N·m/rad or N/m, N·m·s/rad or N·s/m].
KP, KD = 400.0, 20.0


@dataclass(frozen=True)
class SyntheticRun:
    """A finished run: the model, contract columns, summary and scenario YAML."""

    model: mujoco.MjModel
    columns: dict[str, np.ndarray]
    summary: dict[str, Any]
    scenario_yaml: str


def simulate_columns(
    model: mujoco.MjModel,
    duration: float,
    *,
    fault_joint: str = "q3",
    magnitude: float = 0.05,
    onset: float | None = None,
    seed: int = 7,
) -> tuple[dict[str, np.ndarray], float]:
    """Simulate ``duration`` seconds under PD control and fill the contract columns.

    Args:
        model: The arm (1-DOF joints named ``q<i>``).
        duration: Simulated time [s].
        fault_joint: Joint whose encoder gets the bias fault.
        magnitude: Bias [rad or m].
        onset: Fault onset [s]; default 40 % of ``duration``.
        seed: Seed of the encoder noise.

    Returns:
        The columns (one row per tick) and the fault onset [s].
    """
    rng = np.random.default_rng(seed)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    dt = model.opt.timestep
    rows = round(duration / dt)
    joints = [model.joint(j).name for j in range(model.njnt)]
    nq = len(joints)
    onset = 0.4 * duration if onset is None else onset
    fj = joints.index(fault_joint)
    q0 = data.qpos.copy()
    t = np.arange(rows) * dt
    amp = np.where(model.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE, 0.05, 0.3)
    freq = 0.2 + 0.1 * np.arange(nq)
    qref = q0 + amp * np.sin(2 * np.pi * np.outer(t, freq))  # (rows, nq)
    beta = (t >= onset).astype(float)
    noise = rng.normal(0.0, 1e-4, (rows, nq))
    q, qd, y, tau = (np.zeros((rows, nq)) for _ in range(4))
    gravity_ff = np.zeros(nq)
    for k in range(rows):
        q[k], qd[k] = data.qpos, data.qvel
        y[k] = data.qpos + noise[k]
        y[k, fj] += beta[k] * magnitude
        gravity_ff[:] = data.qfrc_bias
        tau[k] = KP * (qref[k] - y[k]) - KD * data.qvel + gravity_ff
        data.ctrl[:] = tau[k]
        mujoco.mj_step(model, data)
    return _columns(joints, t, q, qd, y, qref, tau, beta, magnitude, fj, rng), onset


def _lowpass(x: np.ndarray, alpha: float) -> np.ndarray:
    """First-order filter along axis 0 (vectorised over columns)."""
    out = np.empty_like(x)
    acc = x[0].copy()
    for k in range(x.shape[0]):
        acc += alpha * (x[k] - acc)
        out[k] = acc
    return out


def _columns(joints, t, q, qd, y, qref, tau, beta, magnitude, fj, rng) -> dict[str, np.ndarray]:
    rows, nq = q.shape
    fhat = np.zeros((rows, nq))
    fhat[:, fj] = beta * magnitude
    fhat = _lowpass(fhat, 0.01) + rng.normal(0.0, 2e-4, (rows, nq))
    cols: dict[str, np.ndarray] = {"t": t}
    for i, j in enumerate(joints):
        cols[f"q.{j}"], cols[f"qd.{j}"], cols[f"y.{j}"] = q[:, i], qd[:, i], y[:, i]
        cols[f"qref.{j}"], cols[f"qhat.{j}"] = qref[:, i], y[:, i] - fhat[:, i]
        cols[f"tau_cmd.{j}"], cols[f"tau_act.{j}"] = tau[:, i], tau[:, i]
        cols[f"fhat.{j}"] = fhat[:, i]
    for scheme in ("hgo.dos", "stw_tosmo.gos"):
        for i, j in enumerate(joints):
            r = np.abs(fhat[:, i]) + np.abs(rng.normal(0.0, 1e-3, rows))
            name = f"{scheme}.{j}"
            cols[f"residual.{name}"] = r
            cols[f"threshold.{name}"] = np.full(rows, 0.02)
            cols[f"alarm.{name}"] = r > 0.02
    cols["fault.f1"] = beta
    return cols


def synthetic_run(model: mujoco.MjModel, duration: float = 2.0, **kwargs: Any) -> SyntheticRun:
    """A complete synthetic run (columns, summary as DESIGN.md, scenario YAML)."""
    cols, onset = simulate_columns(model, duration, **kwargs)
    fault_joint = kwargs.get("fault_joint", "q3")
    magnitude = kwargs.get("magnitude", 0.05)
    alarm = cols[f"alarm.stw_tosmo.gos.{fault_joint}"]
    first = int(np.argmax(alarm)) if alarm.any() else None
    t_det = float(cols["t"][first]) if first is not None else None
    fault = {
        "id": "f1",
        "target": "sensor",
        "joint": fault_joint,
        "type": "bias",
        "magnitude": magnitude,
        "onset": onset,
        "end": None,
        "profile": "abrupt",
    }
    detections = []
    if t_det is not None:
        isolated = {"target": "sensor", "joint": fault_joint}
        detections.append(
            {"time": t_det, "residual": f"stw_tosmo.gos.{fault_joint}", "isolated": isolated}
        )
    delay = None if t_det is None else t_det - onset
    summary = {
        "scenario": "synthetic_sensor_bias",
        "seed": kwargs.get("seed", 7),
        "status": "ok",
        "sim_time": duration,
        "steps": len(cols["t"]),
        "wall_time": 1.0,
        "realtime_factor": duration,
        "faults": [fault],
        "detections": detections,
        "metrics": {
            "f1": {
                "detected": t_det is not None,
                "detection_delay": delay,
                "isolated_as": f"sensor:{fault_joint}" if t_det is not None else None,
                "isolation_correct": t_det is not None,
                "isolation_delay": delay,
            }
        },
        "false_alarms": 0,
        "tracking_rmse": {k[5:]: 0.001 for k in cols if k.startswith("qref.")},
        "chattering": {k[5:]: 0.0 for k in cols if k.startswith("qref.")},
    }
    yaml = (
        "name: synthetic_sensor_bias\nrobot: anat5\n"
        f"duration: {duration}\ntimestep: {model.opt.timestep}\nseed: 7\n"
        f"faults:\n  - id: f1\n    target: sensor\n    joint: {fault_joint}\n"
        f"    type: bias\n    magnitude: {magnitude}\n    onset: {onset}\n    profile: abrupt\n"
    )
    return SyntheticRun(model, cols, summary, yaml)
