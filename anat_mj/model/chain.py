"""Module lists: which ANAT modules a robot is made of, in order from the root.

A list such as ``[wheeled, wheeled, prismatic, rotary, rotary, rotary, rotary]``
describes a robot module by module (the patent's modules (10, 100, 300) "releasably
connected to each other to form various configurations"). Two layouts exist:

- a **fixed-base arm**: ``prismatic? rotary{1..32} wrist?``, exactly the arms
  :class:`~anat_mj.model.assemble.Configuration` describes;
- a **mobile robot**: a *floor chain* of wheeled and rotary modules, first a wheeled
  one (the root, on a free joint), each mounted at the previous module's tip, the
  rotary modules turning about the vertical (yaw joints between axles); then
  optionally an arm ``prismatic rotary{1..32} wrist?`` whose lift stands on the deck,
  at the centre of the run of wheeled modules right before it.

Anything else is refused with the index of the offending item, e.g. a wheeled module
above a rotary module of a fixed-base arm: it cannot reach the floor.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import groupby

from anat_mj.errors import ModelParameterError, quote
from anat_mj.model.assemble import Configuration
from anat_mj.model.parameters import MAX_TRUNK_MODULES

__all__ = ["MODULE_TYPES", "ModuleChain", "ModuleChainError"]

#: The module types, as they are written in a module list.
MODULE_TYPES = ("wheeled", "rotary", "prismatic", "wrist")
#: Longest floor chain (wheeled and rotary modules on the floor) [modules].
MAX_FLOOR_MODULES = 32
#: ``NAME*COUNT``: COUNT copies of a module.
_REPEAT = re.compile(r"^\s*([a-z]+)\s*(?:\*\s*(\d+))?\s*$")
#: Most copies one ``NAME*COUNT`` item may ask for (anything more is refused anyway).
_MAX_REPEAT = MAX_TRUNK_MODULES + MAX_FLOOR_MODULES


class ModuleChainError(ModelParameterError):
    """A module list that names an unknown module or cannot be built.

    Attributes:
        index: Index of the offending item in the list as given; None for the list.
        reason: What is wrong and what was expected.
    """

    def __init__(self, key: str, index: int | None, reason: str) -> None:
        self.index, self.reason = index, reason
        where = key if index is None else f"{key}[{index}]"
        super().__init__(f"{where}: {reason}")


@dataclass(frozen=True)
class ModuleChain:
    """A robot as its list of module types, from the root; validated on creation."""

    modules: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "modules", tuple(self.modules))  # hashable, frozen
        _check_layout(self.modules, tuple(range(len(self.modules))), "modules")

    @classmethod
    def parse(cls, items: str | Sequence[object], key: str = "modules") -> ModuleChain:
        """A chain from a list of names, or from one comma-separated string; an item
        ``NAME*COUNT`` stands for COUNT copies (``rotary*4``). Errors name ``key`` and
        the index of the item as given."""
        if isinstance(items, str):
            items = items.split(",") if items.strip() else []
        modules, origin = _expand(items, key)
        _check_layout(modules, origin, key)
        return cls(modules)

    @classmethod
    def of(cls, cfg: Configuration) -> ModuleChain:
        """The module list of a fixed-base arm configuration."""
        lift = ("prismatic",) if cfg.prismatic else ()
        wrist = ("wrist",) if cfg.wrist else ()
        return cls((*lift, *("rotary",) * cfg.trunk, *wrist))

    @property
    def mobile(self) -> bool:
        """Whether the robot stands on wheels (a free-floating base)."""
        return self.modules[0] == "wheeled"

    @property
    def floor(self) -> tuple[str, ...]:
        """The floor chain of a mobile robot (empty for a fixed arm)."""
        if not self.mobile:
            return ()
        return self.modules[: _first(self.modules, "prismatic")]

    @property
    def arm(self) -> tuple[str, ...]:
        """The arm: the whole list on a fixed base; from the lift on a mobile one."""
        return self.modules[len(self.floor) :]

    @property
    def wheels(self) -> int:
        """Number of wheels (two per wheeled module)."""
        return 2 * self.modules.count("wheeled")

    @property
    def name(self) -> str:
        """The model name: a fixed arm keeps its configuration's name; a mobile robot
        is named by its runs of modules, ``anat_w2p1r4``."""
        if not self.mobile:
            return self.configuration().name
        runs = (f"{kind[0]}{len(list(group))}" for kind, group in groupby(self.modules))
        return "anat_" + "".join(runs)

    def configuration(self) -> Configuration:
        """The fixed-base arm's :class:`Configuration`; a mobile robot has none."""
        if self.mobile:
            raise ModelParameterError(
                f"modules: a mobile robot ({', '.join(self.modules)}) is not a fixed-base "
                "arm configuration"
            )
        return Configuration(
            trunk=self.modules.count("rotary"),
            prismatic=self.modules[0] == "prismatic",
            wrist=self.modules[-1] == "wrist",
        )


def _first(modules: tuple[str, ...], kind: str) -> int:
    return modules.index(kind) if kind in modules else len(modules)


def _expand(items: Sequence[object], key: str) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """Names and, for each, the index of the item it came from."""
    if isinstance(items, (bytes, dict)) or not isinstance(items, Sequence):
        raise ModuleChainError(key, None, f"expected a list of module names, got {quote(items)}")
    modules: list[str] = []
    origin: list[int] = []
    expected = f"expected one of {', '.join(MODULE_TYPES)} (or NAME*COUNT)"
    for i, item in enumerate(items):
        match = _REPEAT.match(item) if isinstance(item, str) else None
        if match is None or match[1] not in MODULE_TYPES:
            raise ModuleChainError(key, i, f"{expected}, got {quote(item)}")
        count = int(match[2]) if match[2] is not None else 1
        if not 1 <= count <= _MAX_REPEAT:
            raise ModuleChainError(key, i, f"expected a COUNT of 1..{_MAX_REPEAT}, got {count}")
        modules += [match[1]] * count
        origin += [i] * count
    return tuple(modules), tuple(origin)


def _check_layout(modules: tuple[str, ...], origin: tuple[int, ...], key: str) -> None:
    """Raise ModuleChainError unless ``modules`` is a fixed arm or a mobile robot."""
    if not modules:
        raise ModuleChainError(key, None, "expected at least one module")
    unknown = next((i for i, m in enumerate(modules) if m not in MODULE_TYPES), None)
    if unknown is not None:
        raise ModuleChainError(
            key,
            origin[unknown],
            f"expected one of {', '.join(MODULE_TYPES)}, got {quote(modules[unknown])}",
        )
    if modules[0] != "wheeled":
        _check_arm(modules, 0, origin, key, "fixed-base arm")
        return
    lift = _first(modules, "prismatic")
    for i in range(lift):
        if modules[i] == "wrist":
            raise ModuleChainError(
                key,
                origin[i],
                "the wrist ends an arm: expected it after the rotary "
                "modules of a lift (prismatic) on the base, not in the floor chain",
            )
    if lift > MAX_FLOOR_MODULES:
        raise ModuleChainError(
            key,
            origin[MAX_FLOOR_MODULES],
            f"expected at most {MAX_FLOOR_MODULES} wheeled and rotary modules in the floor chain",
        )
    if lift < len(modules):
        if modules[lift - 1] != "wheeled":
            raise ModuleChainError(
                key,
                origin[lift],
                "a lift (prismatic) stands on a wheeled module's deck: "
                f"expected a wheeled module right before it, got {modules[lift - 1]!r}",
            )
        _check_arm(modules, lift, origin, key, "arm on the mobile base")


def _check_arm(
    modules: tuple[str, ...], start: int, origin: tuple[int, ...], key: str, what: str
) -> None:
    """``modules[start:]`` must read ``prismatic? rotary{1..32} wrist?``."""
    rotary = 0
    for i in range(start, len(modules)):
        kind, err = modules[i], None
        if kind == "wheeled":
            err = (
                f"a wheeled module cannot reach the floor: in a {what} it would ride on "
                f"the {modules[i - 1]} module before it; put wheeled modules first, as a "
                "mobile base"
            )
        elif kind == "prismatic" and i != start:
            err = (
                "the lift (prismatic) stands at the foot of an arm: first in a fixed-base "
                "arm, or right after a wheeled module of a mobile base"
            )
        elif kind == "wrist" and i != len(modules) - 1:
            err = "the wrist ends the arm: expected no module after it"
        elif kind == "wrist" and rotary == 0:
            err = "the wrist mounts on a rotary trunk module: expected one before it"
        elif kind == "rotary":
            rotary += 1
            if rotary > MAX_TRUNK_MODULES:
                err = f"expected at most {MAX_TRUNK_MODULES} rotary trunk modules in an arm"
        if err is not None:
            raise ModuleChainError(key, origin[i], err)
    if rotary == 0:
        raise ModuleChainError(
            key, origin[start], f"a {what} needs a trunk: expected at least one rotary module"
        )
