"""Obstacles: validation, MJCF emitted (string and MjSpec alike), and collision
filtering: obstacles collide with the arm and not with each other."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from anat_mj.model.assemble import build_spec, to_xml
from anat_mj.task.clearance import ClearanceQuery, arm_geoms
from anat_mj.task.errors import TaskDefinitionError
from anat_mj.task.obstacles import Box, Sphere, add_to_spec, add_to_xml, geom_names

QUAT_Z45 = [np.cos(np.pi / 8), 0.0, 0.0, np.sin(np.pi / 8)]
OBSTACLES = [
    Sphere([0.3, 0.2, 0.9], 0.03),
    Box([0.2, -0.2, 0.9], [0.02, 0.03, 0.04], quat=QUAT_Z45, name="crate"),
]


def test_names_and_xml():
    assert geom_names(OBSTACLES) == ("obstacle_0", "obstacle_crate")
    xml = OBSTACLES[1].to_xml(1)
    assert xml.startswith('<geom name="obstacle_crate" type="box"')
    assert 'size="0.02 0.03 0.04"' in xml and 'contype="0" conaffinity="1"' in xml
    assert 'size="0.03"' in OBSTACLES[0].to_xml(0)


def test_spec_and_xml_give_the_same_geoms():
    spec = build_spec()
    assert add_to_spec(spec, OBSTACLES) == ("obstacle_0", "obstacle_crate")
    from_spec = spec.compile()
    from_xml = mujoco.MjModel.from_xml_string(add_to_xml(to_xml(), OBSTACLES))
    for name in geom_names(OBSTACLES):
        a, b = from_spec.geom(name), from_xml.geom(name)
        np.testing.assert_allclose(a.pos, b.pos)
        np.testing.assert_allclose(a.quat, b.quat, atol=1e-9)
        np.testing.assert_allclose(a.size, b.size)
        assert (a.contype, a.conaffinity) == (b.contype, b.conaffinity) == (0, 1)
    np.testing.assert_allclose(from_spec.geom("obstacle_crate").quat, QUAT_Z45, atol=1e-9)


def _contacts(model: mujoco.MjModel, q: np.ndarray) -> set[tuple[str, str]]:
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    pairs = set()
    for contact in data.contact[: data.ncon]:
        names = sorted((model.geom(contact.geom1).name, model.geom(contact.geom2).name))
        pairs.add((names[0], names[1]))
    return pairs


def test_obstacles_collide_with_the_arm_not_with_each_other():
    # at home link3's capsule spans x 0.18..0.31 at y = 0, z = 0.9: a sphere on it
    # and a box overlapping that sphere
    obstacles = [Sphere([0.25, 0.02, 0.9], 0.02), Box([0.25, 0.05, 0.9], [0.02, 0.02, 0.02])]
    spec = build_spec()
    add_to_spec(spec, obstacles)
    model = spec.compile()
    pairs = _contacts(model, model.key_qpos[0])
    assert ("link3_hull", "obstacle_0") in pairs
    assert ("obstacle_0", "obstacle_1") not in pairs
    assert all(a.startswith("link") or b.startswith("link") for a, b in pairs)


def test_clearance_pairs_every_moving_arm_geom_with_every_obstacle():
    spec = build_spec()
    add_to_spec(spec, OBSTACLES)
    model = spec.compile()
    query = ClearanceQuery(model)
    arm = [model.geom(i).name for i in arm_geoms(model)]
    assert arm == [f"link{i}_hull" for i in range(1, 8)]  # not the fixed lift column
    assert len(query) == 2 * len(arm)


def test_clearance_gradient_matches_finite_differences():
    spec = build_spec()
    add_to_spec(spec, [Sphere([0.25, 0.09, 0.92], 0.02)])
    model = spec.compile()
    data = mujoco.MjData(model)
    query = ClearanceQuery(model)
    q = np.array([0.9, 0.3, 0.2, -0.4, 0.1, 0.2, 0.0])

    def closest(qq: np.ndarray):
        data.qpos[:] = qq
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        return query.closest(data)

    base = closest(q)
    h = 1e-6
    numeric = np.array(
        [(closest(q + h * e).distance - closest(q - h * e).distance) / (2 * h) for e in np.eye(7)]
    )
    np.testing.assert_allclose(base.gradient, numeric, atol=1e-5)
    assert np.linalg.norm(base.gradient) > 0.01


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        (lambda: Sphere([0, 0], 0.1), "sphere center"),
        (lambda: Sphere([0, 0, np.inf], 0.1), "finite"),
        (lambda: Sphere([0, 0, 0], 0.0), "radius"),
        (lambda: Sphere([0, 0, 0], "big"), "radius"),
        (lambda: Box([0, 0, 0], [0.1, 0.0, 0.1]), "half_sizes"),
        (lambda: Box([0, 0, 0], [0.1, 0.1, 0.1], quat=[1, 1, 0, 0]), "unit"),
        (lambda: Sphere([0, 0, 0], 0.1, name="a b"), "name"),
    ],
)
def test_invalid_obstacles_are_refused(factory, message):
    with pytest.raises(TaskDefinitionError, match=message):
        factory()


def test_duplicate_names_are_refused():
    with pytest.raises(TaskDefinitionError, match="twice"):
        add_to_spec(build_spec(), [Sphere([0, 0, 0], 0.1, name="a"), Sphere([1, 0, 0], 1, "a")])
    with pytest.raises(TaskDefinitionError, match="worldbody"):
        add_to_xml("<mujoco/>", OBSTACLES)
