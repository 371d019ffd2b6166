"""The wheeled module (patent type 300) and the mobile robots built from module lists
(issue 28, part 1): generated files, names, 0-warning random runs, floor contact."""

from __future__ import annotations

import re
import subprocess
import sys

import mujoco
import numpy as np
import pytest
from conftest import MODELS, REPO

from anat_mj.errors import ModelParameterError, ScenarioError
from anat_mj.model import (
    CHECKED_IN,
    CHECKED_IN_MOBILE,
    ModuleChain,
    ModuleChainError,
    WheeledParameters,
    build_robot,
    robot_spec,
    robot_xml,
    to_xml,
)

W = WheeledParameters()
SCENES = {"anat_mobile5": "scene_mobile", "anat_snake": "scene_snake"}


def scene(name: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(MODELS / f"{SCENES[name]}.xml"))


def with_floor(chain: ModuleChain, wheel: WheeledParameters | None = None) -> mujoco.MjModel:
    """The robot on the scenes' floor (a plane at z = 0, MuJoCo's default friction)."""
    spec = robot_spec(chain, wheel=wheel)
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    return spec.compile()


@pytest.mark.parametrize("name", sorted(CHECKED_IN_MOBILE))
def test_checked_in_mobile_model_equals_generator(name):
    assert (MODELS / f"{name}.xml").read_text() == robot_xml(CHECKED_IN_MOBILE[name]), (
        f"models/{name}.xml is stale: regenerate it with `anat-mj model --modules ...`"
    )


@pytest.mark.parametrize("name", sorted(CHECKED_IN))
def test_a_fixed_arm_module_list_builds_the_same_arm(name):
    cfg = CHECKED_IN[name]
    chain = ModuleChain.of(cfg)
    assert chain.configuration() == cfg and not chain.mobile
    assert robot_xml(chain) == to_xml(cfg.trunk, cfg.prismatic, cfg.wrist)


def test_cli_model_modules(tmp_path):
    def model(*args: str) -> subprocess.CompletedProcess:
        cmd = [sys.executable, "-m", "anat_mj.cli", "model", *args]
        return subprocess.run(cmd, capture_output=True, text=True, cwd=REPO)

    out = tmp_path / "m.xml"
    assert model("--modules", "wheeled*2, prismatic, rotary*4", "-o", str(out)).returncode == 0
    assert out.read_text() == (MODELS / "anat_mobile5.xml").read_text()
    assert model("--modules", "prismatic,rotary*4").stdout == (MODELS / "anat5.xml").read_text()
    bad = model("--modules", "prismatic,rotary,wheeled")
    assert bad.returncode == 2 and "--modules[2]: a wheeled module cannot reach the floor" in (
        bad.stderr
    )
    assert "Traceback" not in bad.stderr
    both = model("--modules", "rotary", "--no-wrist")
    assert both.returncode == 2 and "--no-wrist" in both.stderr


def test_mobile_manipulator_names_and_order():
    m = mujoco.MjModel.from_xml_path(str(MODELS / "anat_mobile5.xml"))
    joints = [m.joint(i).name for i in range(m.njnt)]
    assert joints == ["base", "w1", "w2", "w3", "w4", "q1", "q2", "q3", "q4", "q5"]
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and m.nq == 7 + 4 + 5
    assert [m.actuator(i).name for i in range(m.nu)] == joints[1:]
    sensors = [m.sensor(i).name for i in range(m.nsensor)]
    assert sensors == [*joints[1:], "fault_hook", "imu_gyro", "imu_accel"]
    for i in range(1, 5):
        wheel = m.joint(f"w{i}")
        np.testing.assert_array_equal(wheel.axis, [0, 1, 0])
        assert not m.jnt_limited[wheel.id]
        assert m.actuator(f"w{i}").trnid[0] == wheel.id
        assert m.actuator(f"w{i}").forcerange[1] == W.torque_limit
        tread = m.geom(f"wheel{i}_tread")
        assert tread.priority[0] == 1 and tread.friction[0] == W.tyre_friction
        assert m.geom(f"wheel{i}_tyre").contype[0] == 0  # visual and collision kept apart
        side = 1 if i % 2 else -1  # odd wheels left (+y)
        assert np.sign(m.body(f"wheel{i}").pos[1]) == side
    assert m.joint("q1").type[0] == mujoco.mjtJoint.mjJNT_SLIDE
    assert m.body("column").mass[0] == W.column_mass
    home = m.key("home").qpos
    np.testing.assert_allclose(home[:7], [0, 0, W.wheel_radius, 1, 0, 0, 0])
    assert home[11] == 0.9  # the lift, as on the fixed arms
    np.testing.assert_array_equal(m.actuator_ctrlrange, m.actuator_forcerange)


def test_snake_names_and_order():
    m = mujoco.MjModel.from_xml_path(str(MODELS / "anat_snake.xml"))
    joints = [m.joint(i).name for i in range(m.njnt)]
    assert joints == ["base", "w1", "w2", "q1", "w3", "w4", "q2", "w5", "w6"]
    for q in ("q1", "q2"):  # the floor chain's rotary modules turn about the vertical
        np.testing.assert_allclose(m.joint(q).axis, [0, 0, 1])
    assert m.nbody == 1 + 3 + 6 + 2


@pytest.mark.parametrize("trunk", range(1, 9))
def test_mobile_manipulator_compiles_with_1_to_8_trunk_modules(trunk):
    m = build_robot(ModuleChain.parse(["wheeled*2", "prismatic", f"rotary*{trunk}"]))
    assert m.njnt == 1 + 4 + 1 + trunk and m.nu == 4 + 1 + trunk
    assert m.joint(m.njnt - 1).name == f"q{1 + trunk}"
    assert m.site("tool") is not None


def test_wheeled_module_file_carries_the_documented_defaults():
    m = mujoco.MjModel.from_xml_path(str(MODELS / "modules" / "wheeled.xml"))
    chassis = m.body("chassis")
    assert chassis.mass[0] == W.chassis_mass
    np.testing.assert_allclose(chassis.inertia, W.chassis_inertia(), rtol=1e-5)
    np.testing.assert_allclose(m.site("tip").pos, [W.module_length, 0, 0])
    np.testing.assert_allclose(chassis.pos, [0, 0, W.wheel_radius])
    np.testing.assert_allclose(m.geom("hull").size, [W.module_length / 2, 0.15, 0.04])
    assert 2 * m.geom("hull").size[1] == W.chassis_width
    assert 2 * m.geom("hull").size[2] == W.chassis_height
    for side, y in (("l", W.track / 2), ("r", -W.track / 2)):
        wheel = m.body(f"wheel_{side}")
        np.testing.assert_allclose(wheel.pos, [W.module_length / 2, y, 0])
        assert wheel.mass[0] == W.wheel_mass
        np.testing.assert_allclose(wheel.inertia, W.wheel_inertia(), rtol=1e-5)
        tread = m.geom(f"tread_{side}")
        np.testing.assert_allclose(tread.size[:2], [W.wheel_radius, W.wheel_width / 2])
        assert tread.friction[0] == W.tyre_friction
    assert m.dof_armature[0] == W.armature and m.dof_damping[0] == W.damping
    assert m.dof_frictionloss[0] == W.frictionloss
    assert m.actuator_forcerange[0, 1] == W.torque_limit
    assert m.sensor_noise[0] == W.encoder_noise


@pytest.mark.parametrize("name", sorted(CHECKED_IN_MOBILE))
def test_mobile_robots_run_10_s_of_random_controls_without_warnings(name):
    model = scene(name)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    gen = np.random.default_rng(28)
    lo, hi = model.actuator_ctrlrange.T
    for _ in range(round(10.0 / model.opt.timestep)):
        data.ctrl[:] = gen.uniform(lo, hi)
        mujoco.mj_step(model, data)
    warnings = {
        mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number
    }
    assert not warnings, f"{name}: MuJoCo warnings {warnings}"
    assert np.isfinite(data.qpos).all()
    # on its wheels: neither through the floor nor tipped over
    assert abs(data.qpos[2] - W.wheel_radius) < 0.02, data.qpos[:7]


class Servo:
    """Wheel-speed P servo and a stiff PD holding the arm at its home pose (the lift
    with its load's weight fed forward), as a real controller would. The gains act on
    the last step's velocity, so each must keep gain x timestep below twice the
    joint's inertia: 5 N·m·s/rad against a lifted wheel's 0.0078 kg·m² (armature
    included), 10 against the last trunk module's 0.049 kg·m²."""

    def __init__(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        names = [m.joint(i).name for i in range(1, m.njnt)]
        self.m, self.d = m, d
        self.wheels = [m.joint(n) for n in names if n.startswith("w")]
        self.arm = [m.joint(n) for n in names if n.startswith("q")]
        self.q0 = np.array([d.qpos[j.qposadr[0]] for j in self.arm])
        self.weight = np.array(
            [
                m.body_subtreemass[j.bodyid[0]] * 9.81
                if j.type == mujoco.mjtJoint.mjJNT_SLIDE
                else 0
                for j in self.arm
            ]
        )

    def step(self, omega: float) -> None:
        m, d = self.m, self.d
        for j in self.wheels:
            d.ctrl[m.actuator(j.name).id] = np.clip(5.0 * (omega - d.qvel[j.dofadr[0]]), -20, 20)
        for j, q0, g in zip(self.arm, self.q0, self.weight, strict=True):
            u = g + 400.0 * (q0 - d.qpos[j.qposadr[0]]) - 10.0 * d.qvel[j.dofadr[0]]
            d.ctrl[m.actuator(j.name).id] = np.clip(u, *m.actuator(j.name).ctrlrange)
        mujoco.mj_step(m, d)

    def wheel_angles(self) -> np.ndarray:
        return np.array([self.d.qpos[j.qposadr[0]] for j in self.wheels])


def normal_forces(m: mujoco.MjModel, d: mujoco.MjData) -> dict[str, float]:
    """Sum of the contact normal forces on each geom touching the floor [N]."""
    out: dict[str, float] = {}
    f = np.zeros(6)
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f)
        c = d.contact[i]
        other = c.geom2 if m.geom(c.geom1).name == "floor" else c.geom1
        name = m.geom(other).name
        out[name] = out.get(name, 0.0) + f[0]
    return out


@pytest.mark.parametrize("q2", [0.0, np.pi / 2, -np.pi / 2])
def test_base_at_rest_stands_on_its_wheels_with_its_weight(q2):
    """The base carries the anat5 arm stretched forward, left or right: after 2 s the
    floor's normal forces sum to m·g within 1 %, on the treads only, every wheel
    loaded (it does not tip), the chassis level and at the wheel radius. Measured: the
    sum equals m·g to 1e-8; the least loaded wheel carries 8.6 % of the weight (the
    rear ones, with the arm stretched forward), so 5 % fails a base that starts to tip."""
    m = scene("anat_mobile5")
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    d.qpos[m.joint("q2").qposadr[0]] = q2
    servo = Servo(m, d)
    for _ in range(2000):
        servo.step(0.0)
    forces = normal_forces(m, d)
    weight = m.body_subtreemass[0] * -m.opt.gravity[2]
    assert sum(forces.values()) == pytest.approx(weight, rel=0.01)
    assert sorted(forces) == [f"wheel{i}_tread" for i in range(1, 5)]
    assert min(forces.values()) > 0.05 * weight, forces
    assert abs(d.qpos[2] - W.wheel_radius) < 1e-3
    np.testing.assert_allclose(d.qpos[3:7], [1, 0, 0, 0], atol=1e-3)


def drive(model: mujoco.MjModel, omega: float = 4.0) -> tuple[float, float, float, np.ndarray]:
    """Every wheel at the same speed ``omega`` [rad/s] (1 s ramps up and down, 3 s at
    speed). Returns the base's travel along x, its drift along y [m], its yaw [rad]
    and the wheels' angles [rad]."""
    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key("home").id)
    servo = Servo(model, d)
    for _ in range(500):
        servo.step(0.0)
    x0, y0, a0 = d.qpos[0], d.qpos[1], servo.wheel_angles()
    for k in range(5000):
        servo.step(omega * min(1.0, k / 1000, (5000 - k) / 1000))
    w, z = d.qpos[3], d.qpos[6]
    return d.qpos[0] - x0, d.qpos[1] - y0, 2 * np.arctan2(z, w), servo.wheel_angles() - a0


@pytest.mark.parametrize("name", sorted(CHECKED_IN_MOBILE))
def test_equal_wheel_speeds_drive_straight_by_angle_times_radius(name):
    """Rolling without slip: the base travels each wheel's angle × radius. Measured
    (1.17 m): 0.02 % to 0.08 % more angle than distance (the soft contact's
    penetration, up to 0.06 mm on the most loaded axle, lowers the rolling radius).
    0.5 % allows six times that, and fails on a radius wrong by 0.4 mm or on slip
    (see the low-friction case below); the drift and yaw bounds fail a base that
    does not go straight."""
    dx, dy, yaw, angles = drive(with_floor(CHECKED_IN_MOBILE[name]))
    assert dx > 1.0
    np.testing.assert_allclose(angles * W.wheel_radius, dx, rtol=0.005)
    assert abs(dy) < 1e-3 and abs(yaw) < 1e-3


def test_slipping_wheels_fail_the_rolling_check():
    """The same drive on ice (tyre friction 0.01) with a hard launch: the wheels spin
    (measured: 3.8 times more angle × radius than distance) and the check above fails."""
    ice = WheeledParameters(tyre_friction=0.01)
    dx, _, _, angles = drive(with_floor(CHECKED_IN_MOBILE["anat_snake"], ice), omega=20.0)
    assert (angles * W.wheel_radius).mean() > 1.005 * dx


@pytest.mark.parametrize(
    ("modules", "index", "phrase"),
    [
        (["prismatic", "rotary", "wheeled"], 2, "a wheeled module cannot reach the floor"),
        (["wheeled", "prismatic", "rotary", "wheeled"], 3, "cannot reach the floor"),
        (["rotary*2", "wheeled"], 1, "cannot reach the floor"),
        (["wheeled", "rotary", "prismatic", "rotary"], 2, "stands on a wheeled module"),
        (["wheeled", "wrist"], 1, "the wrist ends an arm"),
        (["wheeled", "prismatic"], 1, "needs a trunk"),
        (["rotary", "prismatic"], 1, "the lift (prismatic) stands at the foot"),
        (["rotary", "wrist", "rotary"], 1, "the wrist ends the arm"),
        (["prismatic", "wrist"], 1, "mounts on a rotary"),
        (["rotary*33"], 0, "at most 32"),
        (["wheeled*33"], 0, "at most 32"),
        (["wheeled", "rotory"], 1, "expected one of wheeled"),
        (["wheeled", 3], 1, "expected one of wheeled"),
        (["rotary*0"], 0, "COUNT"),
        ([], None, "at least one module"),
    ],
)
def test_module_lists_that_cannot_be_built_are_refused(modules, index, phrase):
    with pytest.raises(ModuleChainError) as err:
        ModuleChain.parse(modules, key="robot.modules")
    assert err.value.index == index
    where = "robot.modules" if index is None else f"robot.modules[{index}]"
    assert str(err.value).startswith(f"{where}: ") and phrase in str(err.value)


def test_scenario_robot_modules():
    from anat_mj.config.scenario import parse_schema

    base = {"name": "m", "duration": 1.0}
    fixed = parse_schema({**base, "robot": {"modules": ["prismatic", "rotary*4"]}})
    assert fixed.robot.configuration() == CHECKED_IN["anat5"]
    cases = {
        "robot.modules[2]: a wheeled module cannot reach": ["prismatic", "rotary", "wheeled"],
        "robot.modules: a mobile robot": ["wheeled*2", "prismatic", "rotary*4"],
    }
    for message, modules in cases.items():
        with pytest.raises(ScenarioError, match=rf"^s\.yaml: {re.escape(message)}"):
            parse_schema({**base, "robot": {"modules": modules}}, "s.yaml")
    with pytest.raises(ScenarioError, match="robot: expected either modules or trunk"):
        parse_schema({**base, "robot": {"modules": ["rotary"], "trunk": 1}}, "s.yaml")


@pytest.mark.parametrize(
    ("field", "value"),
    [("wheel_radius", 0.0), ("track", 0.3), ("chassis_height", 0.2), ("chassis_mass", True)],
)
def test_bad_wheeled_parameters_are_refused(field, value):
    with pytest.raises(ModelParameterError, match=field if field != "track" else "clear"):
        WheeledParameters(**{field: value})


def test_wheeled_parameters_reach_the_model():
    w = WheeledParameters(wheel_radius=0.1, track=0.5, chassis_mass=12.0, torque_limit=30.0)
    m = build_robot(CHECKED_IN_MOBILE["anat_mobile5"], wheel=w)
    np.testing.assert_allclose(m.key("home").qpos[:3], [0, 0, 0.1])
    np.testing.assert_allclose(m.geom("wheel3_tread").size[:2], [0.1, w.wheel_width / 2])
    np.testing.assert_allclose(m.body("wheel4").pos, [W.module_length / 2, -0.25, 0])
    assert m.body("chassis2").mass[0] == 12.0
    assert m.actuator("w2").forcerange[1] == 30.0 and m.actuator("q2").forcerange[1] == 20.0
    assert m.numeric("encoder_resolution_w1").data[0] == W.encoder_resolution
