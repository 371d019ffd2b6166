"""Dotted key paths into a scenario mapping: ``faults[0].joint``, ``controller.kp[1]``.

A path is a sequence of mapping keys and list indices. Setting a path creates
missing mapping levels (``fdi.observer.type`` on a base without ``fdi``) but never
missing list items: an index must exist in the base, so a typo like ``faults[3]`` on
a one-fault base is caught at expansion rather than silently growing the list.
"""

from __future__ import annotations

import re
from typing import Any

from anat_mj.config.scenario import format_key_path
from anat_mj.errors import AnatError

__all__ = ["KeyPathError", "parse_key_path", "set_path"]

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_TOKEN = re.compile(rf"({_NAME})|\[(\d+)\]")
#: A whole key path: a name, then ``.name``, ``[index]`` or ``.[index]`` steps.
_PATH = re.compile(rf"{_NAME}(?:\.{_NAME}|\.?\[\d+\])*")


class KeyPathError(AnatError, ValueError):
    """A malformed key path, or one that does not fit the base scenario."""


def parse_key_path(path: str) -> tuple[str | int, ...]:
    """Split ``a.b[2].c`` into ``("a", "b", 2, "c")``.

    Raises:
        KeyPathError: The path is empty or malformed.
    """
    valid = _PATH.match(path)
    end = valid.end() if valid else 0
    if valid and end == len(path):
        return tuple(name or int(index) for name, index in _TOKEN.findall(path))
    if not valid and re.match(r"\[\d+\]", path):
        raise KeyPathError(f"malformed key path {path!r}: starts with an index")
    if valid and path[end] == ".":
        end += 1  # a dot must be followed by a name or an index
    if end == len(path):  # empty, or a trailing dot
        raise KeyPathError(f"malformed key path {path!r}")
    raise KeyPathError(f"malformed key path {path!r} at character {end}")


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``value`` at ``path`` in ``data`` (in place).

    Raises:
        KeyPathError: The path goes through a scalar, or indexes past a list's end.
    """
    parts = parse_key_path(path)
    node: Any = data
    for i, part in enumerate(parts):
        where = format_key_path(parts[:i])
        if isinstance(part, int):
            if not isinstance(node, list):
                raise KeyPathError(f"{path}: {where} is not a list, cannot index [{part}]")
            if part >= len(node):
                raise KeyPathError(
                    f"{path}: index [{part}] is out of range: the base has "
                    f"{len(node)} item(s) under {where}"
                )
        elif not isinstance(node, dict):
            raise KeyPathError(
                f"{path}: {where} is a {type(node).__name__}, not a mapping with key {part!r}"
            )
        if i == len(parts) - 1:
            node[part] = value
        elif isinstance(part, str):  # a missing level is created
            node = node.setdefault(part, [] if isinstance(parts[i + 1], int) else {})
        else:
            node = node[part]
