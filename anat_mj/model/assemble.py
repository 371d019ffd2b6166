"""Assemble ANAT arms from module MJCF files with MuJoCo's MjSpec.

The hardware is modular (modules releasably connected in any number, US patent
6,323,615); so is the model: every configuration is built by attaching copies of
``models/modules/{prismatic,rotary,wrist}.xml`` at the previous module's ``tip``
site. Names that are part of the contract are set afterwards: joint ``q<i>``
(thesis numbering from the base), actuator ``q<i>`` and encoder sensor ``q<i>``
(addressed by their joint), body ``link<i>``, tool site ``tool``.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from anat_mj.errors import ModelParameterError
from anat_mj.model.parameters import MAX_TRUNK_MODULES, ModelParameters
from anat_mj.model.paths import modules_dir
from anat_mj.model.roles import RESOLUTION_PREFIX as RESOLUTION_PREFIX  # re-exported
from anat_mj.model.roles import apply_parameters

__all__ = [
    "Configuration",
    "add_fault_hook",
    "adopt_root_classes",
    "attach_module",
    "build",
    "build_spec",
    "rename_module",
    "root_spec",
    "shape_lift",
    "shape_rotary",
    "shape_wrist",
    "to_xml",
]

#: Name of the ``user`` sensor that makes MuJoCo call ``mjcb_sensor`` (stage pos).
FAULT_HOOK_SENSOR = "fault_hook"
#: Height of the lift carriage in the ``home`` keyframe [m].
HOME_LIFT_HEIGHT = 0.9


@dataclass(frozen=True)
class Configuration:
    """Which modules make the arm: ``trunk`` rotary modules (1..32), with or
    without the lift (prismatic) module below and the 3-DOF wrist above."""

    trunk: int = 3
    prismatic: bool = True
    wrist: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.trunk, bool) or not isinstance(self.trunk, int):
            raise ModelParameterError(f"trunk: expected an integer 1..32, got {self.trunk!r}")
        if not 1 <= self.trunk <= MAX_TRUNK_MODULES:
            raise ModelParameterError(
                f"trunk: expected 1..{MAX_TRUNK_MODULES} modules, got {self.trunk}"
            )

    @property
    def name(self) -> str:
        lift = "" if self.prismatic else "_noprismatic"
        return f"anat_t{self.trunk}{lift}" + ("" if self.wrist else "_nowrist")

    @property
    def njoints(self) -> int:
        return int(self.prismatic) + self.trunk + 3 * int(self.wrist)


def rename_module(spec: mujoco.MjSpec, prefix: str, first_joint: int) -> int:
    """Give a freshly attached module's joints, actuators, sensors, bodies, geoms
    and sites their contract names. Returns the number of joints renamed."""
    suffixes = ("", "_b", "_c")
    for offset, suffix in enumerate(suffixes):
        joint = spec.joint(f"{prefix}joint{suffix}")
        if joint is None:
            return offset
        q = f"q{first_joint + offset}"
        joint.name = q
        actuator = spec.actuator(f"{prefix}motor{suffix}")
        actuator.name, actuator.target = q, q
        sensor = spec.sensor(f"{prefix}encoder{suffix}")
        sensor.name, sensor.objname = q, q
        body = spec.body(f"{prefix}link{suffix}")
        body.name = f"link{first_joint + offset}"
        for geom in body.geoms:
            stem = geom.name.removeprefix(prefix).removesuffix(suffix) or "geom"
            geom.name = f"{body.name}_{stem}"
        for site in body.sites:
            site.name = "tool" if site.name == f"{prefix}tool" else f"{body.name}_tip"
    return len(suffixes)


def adopt_root_classes(spec: mujoco.MjSpec, prefixes: list[str]) -> None:
    """Point attached elements at the root's default classes and drop the
    per-module copies that attach makes, so the file has one set of classes."""

    def unprefixed(name: str) -> str | None:
        """``name`` without the module prefix it starts with; None without one."""
        return next((name.removeprefix(p) for p in prefixes if name.startswith(p)), None)

    for elements in (spec.bodies, spec.joints, spec.geoms, spec.sites, spec.actuators):
        for element in elements:
            if element.classname is not None:
                name = unprefixed(element.classname.name)
                if name is not None:
                    element.classname = spec.find_default(name)
    for body in spec.bodies:
        body.childclass = unprefixed(body.childclass) or body.childclass
    for geom in spec.geoms:
        geom.material = unprefixed(geom.material) or geom.material
    for material in list(spec.materials):
        if any(material.name.startswith(prefix) for prefix in prefixes):
            spec.delete(material)
    for prefix in prefixes:
        main = spec.find_default(f"{prefix}main")
        if main is not None:
            spec.delete(main)


def _apply_parameters(spec: mujoco.MjSpec, p: ModelParameters, cfg: Configuration) -> None:
    """Write the parameters onto the attached elements (and the classes, so the
    written MJCF stays compact)."""
    mass = cfg.trunk * p.module_mass + (p.lift_mass if cfg.prismatic else 0.0)
    apply_parameters(spec, p, mass + (sum(p.wrist_masses) if cfg.wrist else 0.0))


def shape_lift(body: mujoco.MjsBody, p: ModelParameters) -> None:
    body.mass = p.lift_mass
    body.ipos = [p.l1, 0, 0]
    body.inertia = [p.module_ixx, p.module_ixx, p.module_izz]
    body.sites[0].pos = [p.l1, 0, 0]
    arm = next(g for g in body.geoms if g.name.endswith("_arm"))
    arm.size = [p.l1 / 2, 0.02, 0.02]
    arm.pos = [p.l1 / 2, 0, 0]


def shape_rotary(body: mujoco.MjsBody, p: ModelParameters) -> None:
    length = p.link_length
    body.mass = p.module_mass
    body.ipos = [length, 0, 0]
    body.inertia = [p.module_ixx, p.module_ixx, p.module_izz]
    body.sites[0].pos = [length, 0, 0]
    for geom in body.geoms:
        stem = geom.name.split("_", 1)[1]
        if stem.startswith("plate"):
            geom.size = [length / 2, geom.size[1], geom.size[2]]
            geom.pos = [length / 2, 0, geom.pos[2]]
        elif stem == "web":
            geom.pos = [length, 0, 0]
        elif stem == "hull":
            geom.fromto = [0, 0, 0, length, 0, 0]


def shape_wrist(spec: mujoco.MjSpec, first: int, p: ModelParameters) -> None:
    a, b, c = (spec.body(f"link{first + k}") for k in range(3))
    a.pos, b.pos, c.pos = [0, 0, p.l2], [p.l3, 0, 0], [0, -p.l4, 0]
    ipos = ([p.l3, 0, 0], [0, -p.l4, 0], [0, 0, -p.l5])
    for body, mass, com, inertia in zip(
        (a, b, c), p.wrist_masses, ipos, p.wrist_inertias, strict=True
    ):
        body.mass, body.ipos, body.inertia = mass, com, [inertia] * 3
    for body, end in ((a, [p.l3, 0, 0]), (b, [0, -p.l4, 0])):
        for geom in body.geoms:
            if geom.name.endswith("_hull"):
                geom.fromto = [0, 0, 0, *end]


def root_spec(wheels: bool) -> mujoco.MjSpec:
    """The shared default classes, the empty world every robot is assembled in.

    Args:
        wheels: Keep the ``wheel`` class (and ``tread``) and the ``anat_tyre``
            material; without wheels they are dropped, so that a fixed arm's file is
            what it was before the wheeled module existed.
    """
    spec = mujoco.MjSpec.from_file(str(modules_dir() / "defaults.xml"))
    if not wheels:
        spec.delete(spec.find_default("wheel"))  # and its child class, tread
        spec.delete(spec.material("anat_tyre"))
    return spec


def attach_module(
    spec: mujoco.MjSpec, tip: mujoco.MjsSite, module: str, body: str, prefix: str, first: int
) -> int:
    """Attach a copy of ``module``'s ``body`` at ``tip`` and name its elements from joint
    ``first`` on (:func:`rename_module`). Returns the number of its joints."""
    tip.attach_body(
        mujoco.MjSpec.from_file(str(modules_dir() / f"{module}.xml")).body(body), prefix, ""
    )
    return rename_module(spec, prefix, first)


def build_spec(
    trunk: int = 3,
    prismatic: bool = True,
    wrist: bool = True,
    params: ModelParameters | None = None,
) -> mujoco.MjSpec:
    """Assemble an ANAT arm as an MjSpec (not compiled). See :func:`build`."""
    cfg = Configuration(trunk=trunk, prismatic=prismatic, wrist=wrist)
    p = params if params is not None else ModelParameters()
    spec = root_spec(wheels=False)
    spec.modelname = cfg.name
    prefixes: list[str] = []
    next_joint = 1
    if prismatic:
        mount = spec.worldbody.add_site(name="mount")
        prefixes.append("lift_")
        next_joint += attach_module(spec, mount, "prismatic", "base", "lift_", next_joint)
        spec.body("lift_base").name = "base"
        spec.delete(spec.site("mount"))
        shape_lift(spec.body("link1"), p)
        tip = spec.site("link1_tip")
    else:
        base = spec.worldbody.add_body(name="base", childclass="anat")
        h = p.pedestal_height
        base.add_geom(
            name="pedestal",
            default=spec.find_default("visual"),
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[0.04, h / 2, 0],
            pos=[0, 0, h / 2],
            material="anat_column",
        )
        tip = base.add_site(name="base_tip", pos=[0, 0, h])
    for k in range(trunk):
        prefixes.append(f"trunk{k + 1}_")
        index = next_joint
        next_joint += attach_module(spec, tip, "rotary", "link", prefixes[-1], next_joint)
        shape_rotary(spec.body(f"link{index}"), p)
        tip = spec.site(f"link{index}_tip")
    if wrist:
        prefixes.append("wrist_")
        attach_module(spec, tip, "wrist", "link", "wrist_", next_joint)
        shape_wrist(spec, next_joint, p)
    else:
        # Arms without the wrist end at the last module's tip: mark it as the tool.
        tip.parent.add_site(name="tool", pos=list(tip.pos))
    adopt_root_classes(spec, prefixes)
    _apply_parameters(spec, p, cfg)
    add_fault_hook(spec)
    _add_home_key(spec, cfg)
    return spec


def add_fault_hook(spec: mujoco.MjSpec) -> None:
    """A ``user`` sensor at the position stage: without one, MuJoCo never calls
    ``mjcb_sensor``. It is computed after the encoders, so the callback can
    overwrite their readings."""
    spec.add_sensor(
        name=FAULT_HOOK_SENSOR,
        type=mujoco.mjtSensor.mjSENS_USER,
        needstage=mujoco.mjtStage.mjSTAGE_POS,
        dim=1,
    )


def _add_home_key(spec: mujoco.MjSpec, cfg: Configuration) -> None:
    qpos = np.zeros(cfg.njoints)
    if cfg.prismatic:
        qpos[0] = HOME_LIFT_HEIGHT
    spec.add_key(name="home", qpos=qpos.tolist(), ctrl=np.zeros(cfg.njoints).tolist())


@functools.lru_cache(maxsize=64)
def _compiled(
    trunk: int, prismatic: bool, wrist: bool, params: ModelParameters | None
) -> mujoco.MjModel:
    return build_spec(trunk, prismatic, wrist, params).compile()


def build(
    trunk: int = 3,
    prismatic: bool = True,
    wrist: bool = True,
    params: ModelParameters | None = None,
) -> mujoco.MjModel:
    """Build and compile an ANAT arm.

    Args:
        trunk: Number of rotary trunk modules, 1..32.
        prismatic: Put the lift (joint q1) below the trunk.
        wrist: Put the 3-DOF wrist above the trunk.
        params: Physical parameters; the documented defaults when None.

    Returns:
        A compiled model of its own (callers may modify it). Joints are ``q1..qn``
        from the base. Compiling takes tens of ms; each configuration is compiled
        once per process and copied (about 1 ms).
    """
    Configuration(trunk=trunk, prismatic=prismatic, wrist=wrist)  # validate before hashing
    return copy.deepcopy(_compiled(trunk, prismatic, wrist, params))


def to_xml(
    trunk: int = 3,
    prismatic: bool = True,
    wrist: bool = True,
    params: ModelParameters | None = None,
) -> str:
    """The MJCF text of an assembled arm, as checked into ``models/``."""
    spec = build_spec(trunk, prismatic, wrist, params)
    spec.compile()
    return spec.to_xml()
