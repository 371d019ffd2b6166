"""Component ("system") faults, thesis §2.3.4: changes to the true model at onset.

They are applied by the plant before each physics step, at the step's start time,
to its private model copy; :meth:`ComponentFault.restore` undoes them on reset.

- ``payload``: a point mass m·β [kg] at the ``tool`` site, merged into the site's body
  (mass, centre of mass and inertia by the parallel-axis theorem), then
  ``mj_setConst`` on a scratch MjData so MuJoCo's derived constants follow.
- ``friction``: viscous ``dof_damping`` raised by m·β [N·s/m or N·m·s/rad].
- ``frictionloss``: dry ``dof_frictionloss`` raised by m·β [N or N·m].
- ``locked``: while β > 0.5, the joint's limits collapse onto the position it had at
  engagement (a two-sided mechanical stop, solved by MuJoCo's constraint solver, so
  the reaction torque reaches the rest of the arm), with a stiff ``solref`` of two
  timesteps; released (old range restored) when β drops.
"""

from __future__ import annotations

import mujoco
import numpy as np

from anat_mj.faults.profiles import Profile
from anat_mj.faults.spec import FaultSpec

__all__ = ["ComponentFault"]


class ComponentFault:
    """One component fault on the plant's private model.

    Args:
        spec: The definition.
        model: The plant's private MjModel (modified in place).
        data: The plant's MjData (read for the locking position).
        joint: Joint index (unused by ``payload``).
        rng: This fault's stream (intermittent jitter).
    """

    def __init__(
        self,
        spec: FaultSpec,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        joint: int,
        rng: np.random.Generator,
    ) -> None:
        self.kind = spec.type
        self.m = spec.magnitude
        self.profile = Profile(spec, rng)
        self._model, self._data = model, data
        self._joint = joint
        self._dof = int(model.jnt_dofadr[joint]) if joint >= 0 else -1
        self._update = getattr(self, f"_{self.kind}")
        if self.kind == "payload":
            self._body = int(model.site_bodyid[model.site("tool").id])
            self._site_pos = model.site_pos[model.site("tool").id].copy()
            self._scratch = mujoco.MjData(model)
        m, j, b = model, joint, getattr(self, "_body", 0)
        self._base = {
            "damping": float(m.dof_damping[self._dof]) if self._dof >= 0 else 0.0,
            "frictionloss": float(m.dof_frictionloss[self._dof]) if self._dof >= 0 else 0.0,
            "range": m.jnt_range[j].copy() if j >= 0 else None,
            "limited": int(m.jnt_limited[j]) if j >= 0 else 0,
            "solref": m.jnt_solref[j].copy() if j >= 0 else None,
            "mass": float(m.body_mass[b]),
            "ipos": m.body_ipos[b].copy(),
            "iquat": m.body_iquat[b].copy(),
            "inertia": m.body_inertia[b].copy(),
        }
        self._beta = 0.0

    def update(self, t: float) -> float:
        """Bring the model to β(t) [t in s]; returns β. Only touches it when β changes."""
        beta = self.profile.beta(t)
        if beta != self._beta:
            self._update(beta)
            self._beta = beta
        return beta

    def restore(self) -> None:
        """Undo the fault (the model as it was built)."""
        if self._beta != 0.0:
            self._update(0.0)
        self._beta = 0.0

    def _friction(self, beta: float) -> None:
        self._model.dof_damping[self._dof] = self._base["damping"] + self.m * beta

    def _frictionloss(self, beta: float) -> None:
        self._model.dof_frictionloss[self._dof] = self._base["frictionloss"] + self.m * beta

    def _locked(self, beta: float) -> None:
        m, j, base = self._model, self._joint, self._base
        engaged = beta > 0.5
        if engaged == (self._beta > 0.5):
            return
        if engaged:
            q = float(self._data.qpos[m.jnt_qposadr[j]])
            m.jnt_range[j] = (q, q)
            m.jnt_limited[j] = 1
            m.jnt_solref[j] = (2.0 * m.opt.timestep, 1.0)
        else:
            m.jnt_range[j] = base["range"]
            m.jnt_limited[j] = base["limited"]
            m.jnt_solref[j] = base["solref"]

    def _payload(self, beta: float) -> None:
        m, b, base = self._model, self._body, self._base
        body = [base[key] for key in ("mass", "ipos", "iquat", "inertia")]
        m.body_mass[b], m.body_ipos[b], m.body_inertia[b], m.body_iquat[b] = _merge_point_mass(
            *body, self.m * beta, self._site_pos
        )
        mujoco.mj_setConst(m, self._scratch)


def _merge_point_mass(
    mass: float,
    com: np.ndarray,
    iquat: np.ndarray,
    inertia: np.ndarray,
    added: float,
    at: np.ndarray,
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """A body plus a point mass ``added`` [kg] at ``at`` (body frame) as one body:
    mass [kg], centre of mass, principal inertia [kg·m²] and its frame quaternion."""
    if added == 0.0:
        return mass, com, inertia, iquat
    total = mass + added
    new_com = (mass * com + added * at) / total
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, iquat)
    rot = rot.reshape(3, 3)
    tensor = rot @ np.diag(inertia) @ rot.T
    for mm, p in ((mass, com), (added, at)):
        r = p - new_com
        tensor += mm * (r @ r * np.eye(3) - np.outer(r, r))
    values, vectors = np.linalg.eigh(tensor)
    if np.linalg.det(vectors) < 0:
        vectors[:, 0] = -vectors[:, 0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, vectors.reshape(-1))
    return total, new_com, values, quat
