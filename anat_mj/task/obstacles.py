"""Static obstacles in the scene: spheres and boxes, and how they enter a model.

An obstacle becomes a world-fixed collision geom named ``obstacle_<name>`` with
``contype=0, conaffinity=1``: MuJoCo collides two geoms when
``contype_a & conaffinity_b`` or ``contype_b & conaffinity_a`` is non-zero, and the
arm's collision geoms (class ``collision`` in ``models/modules/defaults.xml``) have
``contype=1, conaffinity=0``. So every obstacle collides with the arm, obstacles never
collide with one another, and the arm still never collides with itself.

Add the same obstacles to the plant's model and to the nominal model the IK solver
owns (the obstacle map is known to the controller; it is not plant truth).
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from anat_mj.errors import quote
from anat_mj.task.errors import TaskDefinitionError, check_number, check_vector

__all__ = [
    "OBSTACLE_PREFIX",
    "Box",
    "Obstacle",
    "Sphere",
    "add_to_spec",
    "add_to_xml",
    "geom_names",
]

#: Prefix of every obstacle geom's name; solvers and metrics find obstacles by it.
OBSTACLE_PREFIX = "obstacle_"
#: ``contype`` / ``conaffinity`` of obstacle geoms (see the module docstring).
OBSTACLE_CONTYPE = 0
OBSTACLE_CONAFFINITY = 1
#: Colour of obstacle geoms (r, g, b, a).
OBSTACLE_RGBA = (0.85, 0.25, 0.2, 0.5)
#: Geom group of obstacles (shown by default in the MuJoCo viewer).
OBSTACLE_GROUP = 1

_NAME = re.compile(r"^[A-Za-z0-9_]+$")


def _vector(value: object, size: int, what: str) -> np.ndarray:
    array = check_vector(value, size, what)
    array.setflags(write=False)
    return array


def _fmt(values: Iterable[float]) -> str:
    return " ".join(f"{v:.12g}" for v in values)


class Obstacle(ABC):
    """A static obstacle: a world-fixed collision geom."""

    name: str | None
    center: np.ndarray
    #: The MuJoCo geom type.
    geom_type: ClassVar[mujoco.mjtGeom]

    @abstractmethod
    def geom_size(self) -> tuple[float, float, float]:
        """MuJoCo's ``size`` of the geom [m]."""

    def geom_quat(self) -> np.ndarray:
        """Orientation (w, x, y, z) of the geom in the world frame (the identity here)."""
        return np.array([1.0, 0.0, 0.0, 0.0])

    def geom_name(self, index: int) -> str:
        """The geom's name: ``obstacle_<name>``, or ``obstacle_<index>`` unnamed."""
        return f"{OBSTACLE_PREFIX}{self.name if self.name is not None else index}"

    def to_xml(self, index: int = 0) -> str:
        """The MJCF ``<geom>`` element (for the ``<worldbody>``)."""
        kind = self.geom_type.name.removeprefix("mjGEOM_").lower()
        size = self.geom_size()
        size_text = _fmt(size[:1] if self.geom_type == mujoco.mjtGeom.mjGEOM_SPHERE else size)
        return (
            f'<geom name="{self.geom_name(index)}" type="{kind}" '
            f'pos="{_fmt(self.center)}" quat="{_fmt(self.geom_quat())}" size="{size_text}" '
            f'contype="{OBSTACLE_CONTYPE}" conaffinity="{OBSTACLE_CONAFFINITY}" '
            f'group="{OBSTACLE_GROUP}" rgba="{_fmt(OBSTACLE_RGBA)}"/>'
        )


def _check_name(name: object) -> str | None:
    if name is None:
        return None
    if not isinstance(name, str) or not _NAME.match(name):
        raise TaskDefinitionError(
            f"name: expected letters, digits or underscores, got {quote(name)}"
        )
    return name


@dataclass(frozen=True, eq=False)
class Sphere(Obstacle):
    """A sphere.

    Parameters
    ----------
    center : array_like, shape (3,)
        Centre in the world frame [m].
    radius : float
        Radius [m], > 0.
    name : str, optional
        Geom name suffix (``obstacle_<name>``); the index in the list when None.
    """

    center: np.ndarray
    radius: float
    name: str | None = None
    geom_type: ClassVar[mujoco.mjtGeom] = mujoco.mjtGeom.mjGEOM_SPHERE

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, 3, "sphere center"))
        object.__setattr__(self, "radius", check_number(self.radius, "sphere radius", unit=" [m]"))
        object.__setattr__(self, "name", _check_name(self.name))

    def geom_size(self) -> tuple[float, float, float]:
        return (self.radius, 0.0, 0.0)


@dataclass(frozen=True, eq=False)
class Box(Obstacle):
    """A box.

    Parameters
    ----------
    center, name
        As for :class:`Sphere`.
    half_sizes : array_like, shape (3,)
        Half extents along the box's own axes [m], each > 0.
    quat : array_like, shape (4,), optional
        Unit quaternion (w, x, y, z) of the box in the world frame; axis-aligned when
        None.
    """

    center: np.ndarray
    half_sizes: np.ndarray
    quat: np.ndarray | None = None
    name: str | None = None
    geom_type: ClassVar[mujoco.mjtGeom] = mujoco.mjtGeom.mjGEOM_BOX

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vector(self.center, 3, "box center"))
        half = _vector(self.half_sizes, 3, "box half_sizes")
        if not np.all(half > 0.0):
            raise TaskDefinitionError(f"box half_sizes: expected values > 0 [m], got {half}")
        object.__setattr__(self, "half_sizes", half)
        if self.quat is not None:
            quat = _vector(self.quat, 4, "box quat")
            norm = float(np.linalg.norm(quat))
            if abs(norm - 1.0) > 1e-6:
                raise TaskDefinitionError(
                    f"box quat: expected a unit quaternion (w, x, y, z), got norm {norm:.9g}"
                )
            quat = quat / norm
            quat.setflags(write=False)
            object.__setattr__(self, "quat", quat)
        object.__setattr__(self, "name", _check_name(self.name))

    def geom_size(self) -> tuple[float, float, float]:
        return (float(self.half_sizes[0]), float(self.half_sizes[1]), float(self.half_sizes[2]))

    def geom_quat(self) -> np.ndarray:
        return super().geom_quat() if self.quat is None else self.quat.copy()


def geom_names(obstacles: Sequence[Obstacle]) -> tuple[str, ...]:
    """The geom names :func:`add_to_spec` / :func:`add_to_xml` give the obstacles."""
    names = [o.geom_name(i) for i, o in enumerate(obstacles)]
    for name in names:
        if names.count(name) > 1:
            raise TaskDefinitionError(f"obstacles: geom name {name!r} used twice in {names}")
    return tuple(names)


def add_to_spec(spec: mujoco.MjSpec, obstacles: Sequence[Obstacle]) -> tuple[str, ...]:
    """Add the obstacles to ``spec``'s world body, in place (before compiling;
    e.g. on :func:`anat_mj.model.assemble.build_spec`'s result).

    Returns
    -------
    tuple of str
        The geom names added.
    """
    names = geom_names(obstacles)
    for name, obstacle in zip(names, obstacles, strict=True):
        if spec.geom(name) is not None:
            raise TaskDefinitionError(f"obstacles: the model already has a geom {name!r}")
        spec.worldbody.add_geom(
            name=name,
            type=obstacle.geom_type,
            size=list(obstacle.geom_size()),
            pos=obstacle.center.tolist(),
            quat=obstacle.geom_quat().tolist(),
            contype=OBSTACLE_CONTYPE,
            conaffinity=OBSTACLE_CONAFFINITY,
            group=OBSTACLE_GROUP,
            rgba=list(OBSTACLE_RGBA),
        )
    return names


def add_to_xml(xml: str, obstacles: Sequence[Obstacle]) -> str:
    """The MJCF text with the obstacles' geoms inserted at the end of its first
    ``<worldbody>``."""
    names = geom_names(obstacles)
    end = xml.find("</worldbody>")
    if end < 0:
        raise TaskDefinitionError("xml: expected an MJCF text with a <worldbody> element")
    for name in names:
        if f'name="{name}"' in xml:
            raise TaskDefinitionError(f"obstacles: the model already has an element {name!r}")
    geoms = "".join(f"    {o.to_xml(i)}\n" for i, o in enumerate(obstacles))
    return xml[:end] + geoms + "  " + xml[end:]
