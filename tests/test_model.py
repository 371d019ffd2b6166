"""The MJCF model checked against the thesis's own formulas (chapter 1, appendix)."""

from __future__ import annotations

import subprocess
import sys

import mujoco
import numpy as np
import pytest
from conftest import MODELS

from anat_mj.model import CHECKED_IN, ModelParameters, build, to_xml
from anat_mj.model.kinematics import dh_tool_pose, tool_jacobian, tool_pose

P = ModelParameters()


def load(name: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(MODELS / f"{name}.xml"))


@pytest.mark.parametrize("name", sorted(CHECKED_IN))
def test_checked_in_model_equals_generator(name):
    cfg = CHECKED_IN[name]
    generated = to_xml(cfg.trunk, cfg.prismatic, cfg.wrist)
    assert (MODELS / f"{name}.xml").read_text() == generated, (
        f"models/{name}.xml is stale: regenerate it with `anat-mj model`"
    )


def appendix_mass_matrix(q: np.ndarray) -> np.ndarray:
    """The thesis appendix's M(q) of the three-module planar trunk."""
    L, m1, m2, m3 = P.link_length, P.module_mass, P.module_mass, P.module_mass
    Izz = P.module_izz
    c2, c3, c23 = np.cos(q[1]), np.cos(q[2]), np.cos(q[1] + q[2])
    L2 = L * L
    M11 = (
        3 * Izz
        + 2 * m3 * L2 * c23
        + 2 * m2 * L2 * c2
        + 2 * m3 * L2 * c3
        + 2 * m3 * L2 * c2
        + m1 * L2
        + 2 * m2 * L2
        + 3 * m3 * L2
    )
    M21 = (
        2 * Izz
        + 2 * m3 * L2 * c3
        + m3 * L2 * c2
        + m2 * L2 * c2
        + m3 * L2 * c23
        + 2 * m3 * L2
        + m2 * L2
    )
    M31 = Izz + m3 * L2 + m3 * L2 * c3 + m3 * L2 * c23
    M22 = 2 * Izz + 2 * m3 * L2 + m2 * L2 + 2 * m3 * L2 * c3
    M32 = Izz + m3 * L2 + m3 * L2 * c3
    M33 = Izz + m3 * L2
    return np.array([[M11, M21, M31], [M21, M22, M32], [M31, M32, M33]])


def test_planar_mass_matrix_equals_appendix(rng):
    model = load("anat3_planar")
    data = mujoco.MjData(model)
    M = np.zeros((model.nv, model.nv))
    for _ in range(100):
        data.qpos[:] = rng.uniform(-np.pi / 2, np.pi / 2, 3)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        M_rigid = M - np.diag(model.dof_armature)
        expected = appendix_mass_matrix(data.qpos)
        np.testing.assert_allclose(M_rigid, expected, rtol=1e-9, atol=0)


def test_planar_tool_position_is_planar_sum(rng):
    model = load("anat3_planar")
    data = mujoco.MjData(model)
    base = model.site("base_tip").pos
    for _ in range(50):
        q = rng.uniform(-np.pi / 2, np.pi / 2, 3)
        pos, _ = tool_pose(model, data, q)
        angles = np.cumsum(q)
        expected = base + P.link_length * np.array(
            [np.cos(angles).sum(), np.sin(angles).sum(), 0.0]
        )
        np.testing.assert_allclose(pos, expected, atol=1e-12)


def test_anat7_tool_pose_equals_dh_product(rng):
    model = load("anat7")
    data = mujoco.MjData(model)
    for _ in range(100):
        q = np.r_[
            rng.uniform(0.57, 1.27),
            rng.uniform(-np.pi / 2, np.pi / 2, 5),
            rng.uniform(-3 * np.pi, 3 * np.pi),
        ]
        pos, rot = tool_pose(model, data, q)
        T = dh_tool_pose(q, P)
        np.testing.assert_allclose(pos, T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(rot, T[:3, :3], atol=1e-6)  # quats are written to 6 digits


def test_anat7_position_equals_eq_1_4(rng):
    """Eq. 1.4, the thesis's closed-form tool position."""
    model = load("anat7")
    data = mujoco.MjData(model)
    L, L1, L2, L3, L4 = P.link_length, P.l1, P.l2, P.l3, P.l4
    for _ in range(20):
        q = np.r_[rng.uniform(0.57, 1.27), rng.uniform(-np.pi / 2, np.pi / 2, 6)]
        s = np.cumsum(q[1:5])  # q2, q2+q3, q2+q3+q4, q2+..+q5
        expected = [
            L4 * np.cos(s[3]) * np.sin(q[5])
            + L3 * np.cos(s[3])
            + L * (np.cos(s[2]) + np.cos(s[1]) + np.cos(s[0]))
            + L1,
            L4 * np.sin(s[3]) * np.sin(q[5])
            + L3 * np.sin(s[3])
            + L * (np.sin(s[2]) + np.sin(s[1]) + np.sin(s[0])),
            -L4 * np.cos(q[5]) + L2 + q[0],
        ]
        pos, _ = tool_pose(model, data, q)
        np.testing.assert_allclose(pos, expected, atol=1e-12)


def test_tool_jacobian_matches_finite_differences(rng):
    model = load("anat7")
    data = mujoco.MjData(model)
    q = np.r_[0.9, rng.uniform(-1, 1, 6)]
    jac = tool_jacobian(model, data, q)
    eps = 1e-7
    for j in range(model.nv):
        dq = np.zeros(model.nv)
        dq[j] = eps
        plus, _ = tool_pose(model, data, q + dq)
        minus, _ = tool_pose(model, data, q - dq)
        np.testing.assert_allclose(jac[:3, j], (plus - minus) / (2 * eps), atol=1e-7)


def test_anat5_only_q1_feels_gravity(rng):
    """Eq. 1.20: the potential energy depends on q1 (and the wrist's q6) only;
    with the trunk axes vertical, gravity loads the lift alone."""
    model = load("anat5")
    data = mujoco.MjData(model)
    moving_mass = model.body_subtreemass[model.body("link1").id]
    assert moving_mass == pytest.approx(P.lift_mass + 4 * P.module_mass)
    for _ in range(20):
        data.qpos[:] = np.r_[rng.uniform(0.57, 1.27), rng.uniform(-1.5, 1.5, 4)]
        data.qvel[:] = 0
        mujoco.mj_forward(model, data)
        gravity = data.qfrc_bias
        assert gravity[0] == pytest.approx(moving_mass * 9.81, rel=1e-12)
        np.testing.assert_allclose(gravity[1:], 0.0, atol=1e-12)


EXPECTED_TYPES = {
    "anat7": ["slide"] + ["hinge"] * 6,
    "anat5": ["slide"] + ["hinge"] * 4,
    "anat3_planar": ["hinge"] * 3,
}


@pytest.mark.parametrize("name", sorted(EXPECTED_TYPES))
def test_joint_names_types_and_ranges(name):
    model = load(name)
    kinds = {int(mujoco.mjtJoint.mjJNT_SLIDE): "slide", int(mujoco.mjtJoint.mjJNT_HINGE): "hinge"}
    types = [kinds[int(model.jnt_type[i])] for i in range(model.njnt)]
    assert types == EXPECTED_TYPES[name]
    for i in range(model.njnt):
        joint = model.joint(i)
        assert joint.name == f"q{i + 1}"
        assert model.actuator(f"q{i + 1}").trnid[0] == i
        assert model.sensor(f"q{i + 1}").objid[0] == i
        if types[i] == "slide":
            np.testing.assert_allclose(joint.range, [0.57, 1.27])
        elif name == "anat7" and i == 6:
            assert not model.jnt_limited[i], "q7 is continuous (table 1.2)"
        else:
            np.testing.assert_allclose(joint.range, [-np.pi / 2, np.pi / 2], atol=1e-5)
            assert model.jnt_limited[i]
    np.testing.assert_allclose(model.opt.gravity, [0, 0, -9.81])
    np.testing.assert_array_equal(model.actuator_ctrlrange, model.actuator_forcerange)
    assert model.key("home") is not None
    assert model.sensor("fault_hook").type == mujoco.mjtSensor.mjSENS_USER


def test_scene_includes_a_model():
    model = mujoco.MjModel.from_xml_path(str(MODELS / "scene.xml"))
    assert model.geom("floor") is not None
    assert model.njnt == 7


def test_module_files_carry_the_documented_defaults():
    rotary = mujoco.MjModel.from_xml_path(str(MODELS / "modules" / "rotary.xml"))
    body = rotary.body("link")
    assert body.mass[0] == P.module_mass
    np.testing.assert_allclose(body.ipos, [P.link_length, 0, 0])
    np.testing.assert_allclose(body.inertia, [P.module_ixx, P.module_ixx, P.module_izz])
    assert rotary.dof_armature[0] == P.rotary_armature
    assert rotary.dof_damping[0] == P.rotary_damping
    assert rotary.dof_frictionloss[0] == P.rotary_frictionloss
    assert rotary.actuator_forcerange[0, 1] == P.rotary_torque_limit
    assert rotary.sensor_noise[0] == P.rotary_encoder_noise
    lift = mujoco.MjModel.from_xml_path(str(MODELS / "modules" / "prismatic.xml"))
    assert lift.body("link").mass[0] == P.lift_mass
    assert lift.dof_armature[0] == P.lift_armature
    assert lift.dof_damping[0] == P.lift_damping
    assert lift.sensor_noise[0] == P.lift_encoder_noise
    wrist = mujoco.MjModel.from_xml_path(str(MODELS / "modules" / "wrist.xml"))
    np.testing.assert_allclose(wrist.body_mass[1:], P.wrist_masses)
    assert wrist.dof_armature[0] == P.wrist_armature
    assert wrist.actuator_forcerange[0, 1] == P.wrist_torque_limit
    np.testing.assert_allclose(wrist.body("link").pos, [0, 0, P.l2])
    np.testing.assert_allclose(wrist.body("link_b").pos, [P.l3, 0, 0])
    np.testing.assert_allclose(wrist.body("link_c").pos, [0, -P.l4, 0])


def _run_random_torques(model: mujoco.MjModel, seed: int, seconds: float = 2.0) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    gen = np.random.default_rng(seed)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(round(seconds / model.opt.timestep)):
        data.ctrl[:] = gen.uniform(lo, hi)
        mujoco.mj_step(model, data)
    warnings = {
        mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number
    }
    assert not warnings, f"{model.names[:20]!r}: MuJoCo warnings {warnings}"
    assert np.isfinite(data.qpos).all()


@pytest.mark.slow
@pytest.mark.parametrize("prismatic", [True, False])
@pytest.mark.parametrize("wrist", [True, False])
def test_every_configuration_compiles_and_runs_without_warnings(prismatic, wrist):
    for trunk in range(1, 33):
        model = build(trunk=trunk, prismatic=prismatic, wrist=wrist)
        assert model.njnt == int(prismatic) + trunk + 3 * int(wrist)
        _run_random_torques(model, seed=trunk)


@pytest.mark.parametrize("name", sorted(CHECKED_IN))
def test_checked_in_models_run_without_warnings(name):
    _run_random_torques(load(name), seed=7)


@pytest.mark.parametrize("bad", [0, 33, -1, 2.5, True])
def test_bad_trunk_is_refused(bad):
    from anat_mj.errors import ModelParameterError

    with pytest.raises(ModelParameterError, match="trunk"):
        build(trunk=bad)


def test_inconsistent_lengths_are_refused():
    from anat_mj.errors import ModelParameterError

    with pytest.raises(ModelParameterError, match="l1 \\+ l2 \\+ l3 \\+ l4"):
        ModelParameters(l1=0.1)


def test_cli_model_writes_the_same_file(tmp_path):
    out = tmp_path / "anat5.xml"
    cmd = [
        sys.executable,
        "-m",
        "anat_mj.cli",
        "model",
        "--trunk",
        "4",
        "--no-wrist",
        "-o",
        str(out),
    ]
    subprocess.run(cmd, check=True, capture_output=True)
    assert out.read_text() == (MODELS / "anat5.xml").read_text()
    bad = subprocess.run(
        [sys.executable, "-m", "anat_mj.cli", "model", "--trunk", "40"],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2
    assert "trunk" in bad.stderr


def test_build_hands_out_independent_copies():
    """build() compiles once per configuration; callers must still own their model."""
    a, b = build(4, True, False), build(4, True, False)
    assert a is not b
    a.body_mass[2] += 1.0
    assert b.body_mass[2] == P.module_mass
    assert build(4, True, False).body_mass[2] == P.module_mass
