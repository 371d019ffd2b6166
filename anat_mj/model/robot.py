"""Assemble any robot a module list describes: a fixed-base arm or a mobile robot.

A fixed-base arm is built by :func:`anat_mj.model.assemble.build_spec`, unchanged. A
mobile robot (:class:`~anat_mj.model.chain.ModuleChain` starting with a wheeled
module) is built with the same MjSpec attach of the same module files: the floor
chain first, each module at the previous one's ``tip``, the root chassis on a free
joint named ``base``; then the arm, its lift on the deck at the centre of the wheeled
run before it (:func:`anat_mj.model.wheeled.add_deck`).

Joint names: ``base`` (free), ``w<i>`` for the wheels (:mod:`anat_mj.model.wheeled`),
``q<i>`` for every other joint, numbered from the root along the chain (the floor
chain's rotary modules first, then the lift and the trunk). Actuators and encoders
carry their joint's name. The lift's column is body ``column``.
"""

from __future__ import annotations

import copy
import functools

import mujoco

from anat_mj.model.assemble import (
    HOME_LIFT_HEIGHT,
    add_fault_hook,
    adopt_root_classes,
    attach_module,
    build_spec,
    root_spec,
    shape_lift,
    shape_rotary,
    shape_wrist,
)
from anat_mj.model.chain import ModuleChain
from anat_mj.model.parameters import ModelParameters, WheeledParameters
from anat_mj.model.roles import apply_parameters
from anat_mj.model.wheeled import add_deck, add_imu, attach_wheeled, home_qpos, shape_column

__all__ = ["build_robot", "robot_spec", "robot_xml"]


def robot_spec(
    chain: ModuleChain,
    params: ModelParameters | None = None,
    wheel: WheeledParameters | None = None,
) -> mujoco.MjSpec:
    """The robot ``chain`` describes, as an MjSpec (not compiled). See :func:`build_robot`."""
    p = params if params is not None else ModelParameters()
    if not chain.mobile:
        cfg = chain.configuration()
        return build_spec(cfg.trunk, cfg.prismatic, cfg.wrist, p)
    w = wheel if wheel is not None else WheeledParameters()
    spec = root_spec(wheels=True)
    spec.modelname = chain.name
    prefixes, run = _floor_chain(spec, chain, p, w)
    root = spec.body("chassis1")
    root.pos = [0, 0, w.wheel_radius]  # the wheels on the floor plane z = 0
    root.add_freejoint(name="base")
    arm_mass = _arm(spec, chain, p, w, add_deck(spec, run, w) if chain.arm else None, prefixes)
    adopt_root_classes(spec, prefixes)
    apply_parameters(spec, p, arm_mass, w)
    add_fault_hook(spec)
    add_imu(spec, root, w)
    model = spec.compile()
    spec.add_key(
        name="home",
        qpos=home_qpos(model, HOME_LIFT_HEIGHT).tolist(),
        ctrl=[0.0] * model.nu,
    )
    return spec


def _floor_chain(
    spec: mujoco.MjSpec,
    chain: ModuleChain,
    p: ModelParameters,
    w: WheeledParameters,
) -> tuple[list[str], list[mujoco.MjsBody]]:
    """Attach the floor chain. Returns the attach prefixes and the run of wheeled
    chassis at its end (where a lift would stand)."""
    tip = spec.worldbody.add_site(name="mount")
    prefixes: list[str] = []
    run: list[mujoco.MjsBody] = []
    wheeled = rotary = 0
    for kind in chain.floor:
        if kind == "wheeled":
            wheeled += 1
            prefixes.append(f"wheeled{wheeled}_")
            chassis = attach_wheeled(spec, tip, wheeled, w)
            run.append(chassis)
            tip = chassis.sites[0]
        else:
            rotary += 1
            prefixes.append(f"yaw{rotary}_")
            attach_module(spec, tip, "rotary", "link", prefixes[-1], rotary)
            shape_rotary(spec.body(f"link{rotary}"), p)
            tip, run = spec.site(f"link{rotary}_tip"), []
    spec.delete(spec.site("mount"))
    return prefixes, run


def _arm(
    spec: mujoco.MjSpec,
    chain: ModuleChain,
    p: ModelParameters,
    w: WheeledParameters,
    deck: mujoco.MjsSite | None,
    prefixes: list[str],
) -> float:
    """Attach the arm (lift, trunk, wrist) on ``deck``. Returns the mass the lift
    carries [kg] (0 without an arm)."""
    if deck is None:
        return 0.0
    first = chain.floor.count("rotary") + 1
    prefixes.append("lift_")
    attach_module(spec, deck, "prismatic", "base", "lift_", first)
    column = spec.body("lift_base")
    column.name = "column"
    shape_column(column, w)
    shape_lift(spec.body(f"link{first}"), p)
    tip = spec.site(f"link{first}_tip")
    trunk = chain.arm.count("rotary")
    for k in range(trunk):
        index = first + 1 + k
        prefixes.append(f"trunk{k + 1}_")
        attach_module(spec, tip, "rotary", "link", prefixes[-1], index)
        shape_rotary(spec.body(f"link{index}"), p)
        tip = spec.site(f"link{index}_tip")
    wrist = chain.arm[-1] == "wrist"
    if wrist:
        prefixes.append("wrist_")
        attach_module(spec, tip, "wrist", "link", "wrist_", first + 1 + trunk)
        shape_wrist(spec, first + 1 + trunk, p)
    else:
        tip.parent.add_site(name="tool", pos=list(tip.pos))
    return p.lift_mass + trunk * p.module_mass + (sum(p.wrist_masses) if wrist else 0.0)


@functools.lru_cache(maxsize=32)
def _compiled(
    chain: ModuleChain, params: ModelParameters | None, wheel: WheeledParameters | None
) -> mujoco.MjModel:
    return robot_spec(chain, params, wheel).compile()


def build_robot(
    chain: ModuleChain,
    params: ModelParameters | None = None,
    wheel: WheeledParameters | None = None,
) -> mujoco.MjModel:
    """Build and compile the robot a module list describes.

    Args:
        chain: The modules from the root (:class:`~anat_mj.model.chain.ModuleChain`).
        params: The arm modules' parameters; the documented defaults when None.
        wheel: The wheeled modules' parameters; the documented defaults when None.

    Returns:
        A compiled model of its own (callers may modify it), compiled once per
        process and copied. A fixed-base arm is exactly :func:`~anat_mj.model.build`'s.
    """
    return copy.deepcopy(_compiled(chain, params, wheel))


def robot_xml(
    chain: ModuleChain,
    params: ModelParameters | None = None,
    wheel: WheeledParameters | None = None,
) -> str:
    """The MJCF text of the robot, as checked into ``models/``."""
    spec = robot_spec(chain, params, wheel)
    spec.compile()
    return spec.to_xml()
