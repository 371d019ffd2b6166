"""Dotted key paths into a scenario mapping: ``faults[0].joint``, ``controller.kp[1]``.

A path is a sequence of mapping keys and list indices. Setting a path creates
missing mapping levels (``fdi.observer.type`` on a base without ``fdi``) but never
missing list items: an index must exist in the base, so a typo like ``faults[3]`` on
a one-fault base is caught at expansion rather than silently growing the list.
"""

from __future__ import annotations

import re
from typing import Any

from anat_mj.errors import AnatError

_TOKEN = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


class KeyPathError(AnatError, ValueError):
    """A malformed key path, or one that does not fit the base scenario."""


def parse_key_path(path: str) -> tuple[str | int, ...]:
    """Split ``a.b[2].c`` into ``("a", "b", 2, "c")``.

    Raises:
        KeyPathError: The path is empty or malformed.
    """
    parts: list[str | int] = []
    pos = 0
    expect_name = True
    while pos < len(path):
        if path[pos] == "." and not expect_name and parts:
            pos += 1
            expect_name = True
            continue
        match = _TOKEN.match(path, pos)
        if match is None or (match.group(1) is not None and not expect_name):
            raise KeyPathError(f"malformed key path {path!r} at character {pos}")
        if match.group(1) is not None:
            parts.append(match.group(1))
        else:
            if not parts:
                raise KeyPathError(f"malformed key path {path!r}: starts with an index")
            parts.append(int(match.group(2)))
        expect_name = False
        pos = match.end()
    if not parts or expect_name:
        raise KeyPathError(f"malformed key path {path!r}")
    return tuple(parts)


def set_path(data: dict[str, Any], path: str, value: Any) -> None:
    """Set ``value`` at ``path`` in ``data`` (in place).

    Raises:
        KeyPathError: The path goes through a scalar, or indexes past a list's end.
    """
    parts = parse_key_path(path)
    node: Any = data
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = _render(parts[:i]) or "(top level)"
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
        if last:
            node[part] = value
        elif isinstance(part, str) and part not in node:
            node[part] = [] if isinstance(parts[i + 1], int) else {}
            node = node[part]
        else:
            node = node[part]


def _render(parts: tuple[str | int, ...]) -> str:
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else part)
    return text
