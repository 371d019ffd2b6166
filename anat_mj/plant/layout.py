"""What the plant needs to know about a model's names and addresses, and the checks
of faults against the model."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from anat_mj.errors import ModelParameterError
from anat_mj.faults.spec import FaultSpec, fault_error, resolved_id

__all__ = ["ModelLayout", "check_faults"]


@dataclass(frozen=True)
class ModelLayout:
    """Indices of the contract names in one model.

    Attributes:
        n: Number of joints (= nq = nv = nu).
        joint_names: ``("q1", ..., "qn")``.
        joint_index: name -> joint index.
        actuator_of_joint: (n,) actuator id of each joint (consecutive).
        sensor_adr0: ``sensordata`` address of q1's encoder (encoders are consecutive).
        q_range: (n, 2) joint range [m or rad], ±inf where unlimited.
        force_limit: (nu,) symmetric actuator force limit [N or N·m], inf if none.
        name: The model's name.
    """

    n: int
    joint_names: tuple[str, ...]
    joint_index: dict[str, int]
    actuator_of_joint: np.ndarray
    sensor_adr0: int
    q_range: np.ndarray
    force_limit: np.ndarray
    name: str

    @staticmethod
    def of(m: mujoco.MjModel) -> ModelLayout:
        """Read and check the layout. Raises ModelParameterError naming what is missing."""
        n = m.njnt
        names = tuple(m.joint(i).name for i in range(n))
        if names != tuple(f"q{i + 1}" for i in range(n)) or m.nq != n or m.nv != n:
            raise ModelParameterError(
                f"Plant model: expected 1-DOF joints named q1..q{n}, got {names}"
            )
        acts = np.array([_id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, q) for q in names])
        sensors = [_id(m, mujoco.mjtObj.mjOBJ_SENSOR, q) for q in names]
        adr = m.sensor_adr[sensors]
        for q, a, s in zip(names, acts, sensors, strict=True):
            if m.actuator_trnid[a, 0] != names.index(q) or m.sensor_type[s] != (
                mujoco.mjtSensor.mjSENS_JOINTPOS
            ):
                raise ModelParameterError(
                    f"Plant model: actuator and jointpos sensor '{q}' must act on joint '{q}'"
                )
        if not (np.diff(acts) == 1).all() or not (np.diff(adr) == 1).all():
            raise ModelParameterError(
                "Plant model: actuators and encoders must be in joint order q1..qn"
            )
        user_pos = (m.sensor_type == mujoco.mjtSensor.mjSENS_USER) & (
            m.sensor_needstage == mujoco.mjtStage.mjSTAGE_POS
        )
        if not user_pos.any():
            raise ModelParameterError(
                "Plant model: expected a `user` sensor of needstage 'pos' (fault_hook); "
                "without one MuJoCo never calls mjcb_sensor"
            )
        q_range = m.jnt_range.copy()
        q_range[~m.jnt_limited.astype(bool)] = (-np.inf, np.inf)
        return ModelLayout(
            n=n,
            joint_names=names,
            joint_index={q: i for i, q in enumerate(names)},
            actuator_of_joint=acts,
            sensor_adr0=int(adr[0]),
            q_range=q_range,
            force_limit=_force_limits(m),
            name=m.names.split(b"\x00", 1)[0].decode() or "model",
        )


def _id(m: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(m, kind, name)
    if i < 0:
        raise ModelParameterError(f"Plant model: no {kind.name[6:].lower()} named '{name}'")
    return i


def _force_limits(m: mujoco.MjModel) -> np.ndarray:
    out = np.full(m.nu, np.inf)
    for i in range(m.nu):
        if m.actuator_forcelimited[i]:
            out[i] = np.abs(m.actuator_forcerange[i]).min()
        elif m.actuator_ctrllimited[i]:
            out[i] = np.abs(m.actuator_ctrlrange[i]).min() * abs(m.actuator_gainprm[i, 0])
    return out


def check_faults(specs: Sequence[FaultSpec], layout: ModelLayout) -> tuple[str, ...]:
    """Model-dependent checks. Returns the resolved ids.

    Raises:
        FaultDefinitionError: via :func:`fault_error`, naming the fault and the field.
    """
    ids: list[str] = []
    for spec in specs:
        if not isinstance(spec, FaultSpec):
            raise fault_error("?", "target", f"expected a FaultSpec, got {type(spec).__name__}")
        fid = resolved_id(spec)
        if fid in ids:
            raise fault_error(fid, "id", "duplicate id; give the faults distinct ids")
        ids.append(fid)
        if spec.type == "payload":
            continue
        if spec.joint not in layout.joint_index:
            raise fault_error(
                fid, "joint", f"expected one of {list(layout.joint_names)}, got {spec.joint!r}"
            )
        j = layout.joint_index[spec.joint]
        lo, hi = layout.q_range[j]
        if spec.type == "garbage" and not (np.isfinite(lo) and np.isfinite(hi)):
            raise fault_error(fid, "joint", f"garbage needs a limited joint; {spec.joint} is not")
        if spec.type == "saturation" and not np.isfinite(layout.force_limit[j]):
            raise fault_error(fid, "joint", f"saturation needs a force-limited actuator on {j}")
    return tuple(ids)
