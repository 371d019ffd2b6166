"""YAML files in: a safe loader that refuses a key given twice, one-line errors.

Scenario and sweep files are read here; every failure is a
:class:`~anat_mj.errors.ScenarioError` naming the file and, for a parse error, the line
and column.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from anat_mj.errors import ScenarioError


class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.safe_load``, but a key given twice in one mapping is an error (plain YAML
    loading keeps the last value and loses the others silently)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self.construct_object(key_node, deep=deep)
            try:
                duplicate = key in seen
                seen.add(key)
            except TypeError:
                continue  # an unhashable key: the SafeLoader names it
            if duplicate:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
        return super().construct_mapping(node, deep=deep)


def _yaml_message(exc: yaml.YAMLError) -> str:
    """One line: where in the file, and what the parser expected."""
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem_mark is not None:
        mark = exc.problem_mark
        context = f" ({exc.context})" if exc.context else ""
        return f"line {mark.line + 1}, column {mark.column + 1}: {exc.problem}{context}"
    if isinstance(exc, yaml.reader.ReaderError):
        return f"character {exc.position}: {exc.reason}"
    return " ".join(str(exc).split())


def read_yaml(path: Path, what: str = "scenario") -> dict[str, Any]:
    """Read a mapping from ``path`` with a safe loader, or raise ScenarioError.

    Args:
        path: The YAML file.
        what: What the file holds, for messages (``scenario``, ``sweep``).
    """
    source = str(path)
    if not path.exists():
        raise ScenarioError(f"{source}: no such file")
    if path.is_dir():
        raise ScenarioError(f"{source}: is a directory, expected a {what} YAML file")
    try:
        data = yaml.load(path.read_text(), Loader=_UniqueKeyLoader)  # a SafeLoader
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: malformed YAML at {_yaml_message(exc)}") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{source}: not a text file") from None
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read: {exc.strerror or exc}") from None
    if data is None:
        raise ScenarioError(f"{source}: empty file, expected a {what} mapping")
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{source}: (top level): expected a mapping of {what} keys, got {type(data).__name__}"
        )
    return data
