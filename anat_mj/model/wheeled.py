"""The wheeled module (patent type 300) in an assembled robot: attach, name, shape.

``models/modules/wheeled.xml`` is a chassis segment with a transverse axle carrying
two motorised wheels. Contract names, numbered from the root: the ``k``-th wheeled
module's chassis is body ``chassis<k>`` (site ``chassis<k>_tip``); its left (+y)
wheel is joint, actuator, encoder ``w<2k-1>`` on body ``wheel<2k-1>``, its right
(-y) wheel ``w<2k>`` on ``wheel<2k>``.
"""

from __future__ import annotations

import mujoco
import numpy as np

from anat_mj.model.parameters import WheeledParameters
from anat_mj.model.paths import modules_dir

__all__ = ["add_deck", "add_imu", "attach_wheeled", "home_qpos", "shape_column"]

#: Name of the IMU site on the root chassis, and prefix of its sensors.
IMU = "imu"


def attach_wheeled(
    spec: mujoco.MjSpec,
    tip: mujoco.MjsSite,
    k: int,
    w: WheeledParameters,
) -> mujoco.MjsBody:
    """Attach the ``k``-th wheeled module (1-based) at ``tip``, give it its contract
    names and shape it from ``w``. Returns its chassis body."""
    prefix = f"wheeled{k}_"
    module = mujoco.MjSpec.from_file(str(modules_dir() / "wheeled.xml"))
    tip.attach_body(module.body("chassis"), prefix, "")
    chassis = spec.body(f"{prefix}chassis")
    chassis.name = f"chassis{k}"
    for geom in chassis.geoms:
        geom.name = f"chassis{k}_{geom.name.removeprefix(prefix)}"
    chassis.sites[0].name = f"chassis{k}_tip"
    for side, i in (("l", 2 * k - 1), ("r", 2 * k)):
        q = f"w{i}"
        spec.joint(f"{prefix}joint_{side}").name = q
        actuator = spec.actuator(f"{prefix}motor_{side}")
        actuator.name, actuator.target = q, q
        sensor = spec.sensor(f"{prefix}encoder_{side}")
        sensor.name, sensor.objname = q, q
        wheel = spec.body(f"{prefix}wheel_{side}")
        wheel.name = f"wheel{i}"
        for geom in wheel.geoms:
            stem = geom.name.removeprefix(prefix).removesuffix(f"_{side}")
            geom.name = f"wheel{i}_{stem}"
    _shape(chassis, w)
    return chassis


def _shape(chassis: mujoco.MjsBody, w: WheeledParameters) -> None:
    """Sizes, masses and inertias from the parameters (the file holds the defaults)."""
    half = w.module_length / 2
    chassis.pos = [0, 0, 0]  # at the previous tip; the root is lifted by the free joint
    chassis.mass, chassis.ipos = w.chassis_mass, [half, 0, 0]
    chassis.inertia = list(w.chassis_inertia())
    chassis.sites[0].pos = [w.module_length, 0, 0]
    for geom in chassis.geoms:
        geom.pos = [half, 0, 0]
        if geom.type == mujoco.mjtGeom.mjGEOM_BOX:
            geom.size = [half, w.chassis_width / 2, w.chassis_height / 2]
        else:  # the axle
            geom.size = [geom.size[0], w.track / 2, 0]
    for body, y in zip(chassis.bodies, (w.track / 2, -w.track / 2), strict=True):
        body.pos = [half, y, 0]
        body.mass, body.ipos, body.inertia = w.wheel_mass, [0, 0, 0], list(w.wheel_inertia())
        for geom in body.geoms:
            if geom.name.endswith("_hub"):
                geom.size = [geom.size[0], w.wheel_width / 2 + 0.001, 0]
            else:
                geom.size = [w.wheel_radius, w.wheel_width / 2, 0]
            if geom.name.endswith("_tread"):
                geom.friction = [w.tyre_friction, geom.friction[1], geom.friction[2]]


def add_deck(
    spec: mujoco.MjSpec, run: list[mujoco.MjsBody], w: WheeledParameters
) -> mujoco.MjsSite:
    """The site a lift stands on: on top of the chassis, at the centre of ``run`` (the
    consecutive wheeled modules right before the lift), so the arm's weight is shared
    by all their axles."""
    n = len(run)
    j = n // 2  # the chassis under the centre (at an even count: its rear end)
    x = (n / 2 - j) * w.module_length
    return run[j].add_site(name="deck", pos=[x, 0, w.chassis_height / 2])


def shape_column(column: mujoco.MjsBody, w: WheeledParameters) -> None:
    """Give the lift's column an explicit mass on a mobile base. On a fixed arm the
    column is welded to the world and its mass never matters; here the base carries
    it. A solid cylinder of the column's visual size."""
    geom = next(g for g in column.geoms if g.type == mujoco.mjtGeom.mjGEOM_CYLINDER)
    r, half = float(geom.size[0]), float(geom.size[1])
    m = w.column_mass
    radial = m * (3 * r * r + (2 * half) ** 2) / 12.0
    column.mass, column.ipos = m, list(geom.pos)
    column.inertia = [radial, radial, m * r * r / 2.0]
    column.explicitinertial = True


def add_imu(spec: mujoco.MjSpec, root: mujoco.MjsBody, w: WheeledParameters) -> None:
    """An IMU at the root chassis's centre: what a real mobile base can measure of its
    own motion besides the wheel encoders (gyro ``imu_gyro``, accelerometer
    ``imu_accel``; the noise attribute holds each std, as for the encoders)."""
    root.add_site(name=IMU, pos=[w.module_length / 2, 0, 0])
    for kind, noise in (("gyro", w.imu_gyro_noise), ("accel", w.imu_accel_noise)):
        spec.add_sensor(
            name=f"{IMU}_{kind}",
            type=mujoco.mjtSensor.mjSENS_GYRO
            if kind == "gyro"
            else mujoco.mjtSensor.mjSENS_ACCELEROMETER,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=IMU,
            noise=noise,
        )


def home_qpos(model: mujoco.MjModel, lift_height: float) -> np.ndarray:
    """``qpos`` of the ``home`` keyframe: the base at rest where it was built, the
    wheels at 0, the lift at ``lift_height`` [m], every rotary joint at 0."""
    qpos = model.qpos0.copy()
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
            qpos[model.jnt_qposadr[j]] = lift_height
    return qpos
