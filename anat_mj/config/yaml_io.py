"""YAML files in: a safe loader that refuses a key given twice, one-line errors.

Scenario and sweep files are read here; every failure is a
:class:`~anat_mj.errors.ScenarioError` naming the file and, for a parse error, the line
and column. Hostile files are refused while they are parsed, before their values are
built: more than :data:`MAX_FILE_BYTES`, nesting deeper than :data:`MAX_DEPTH`, or
aliases that would expand to more than :data:`MAX_ALIAS_NODES` nodes (a "billion
laughs" file), and bytes that are not UTF-8 (named with their offset).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from anat_mj.errors import ScenarioError

__all__ = ["MAX_ALIAS_NODES", "MAX_DEPTH", "MAX_FILE_BYTES", "decode_utf8", "read_yaml"]

#: Largest file read [bytes]; scenario and sweep files are a few kB.
MAX_FILE_BYTES = 4 * 1024 * 1024
#: Deepest nesting of mappings and lists; scenarios nest about 5 deep. PyYAML's composer
#: recurses once per level, so a 5,000-deep file would otherwise hit Python's stack limit.
MAX_DEPTH = 64
#: Most nodes that aliases (``*name``) may add to a file once expanded. Anchors and
#: merge keys have honest uses (one joint map shared by two keys), so they are kept,
#: but nine nested aliases of ten items each expand to 10⁹ nodes.
MAX_ALIAS_NODES = 10_000


class _LimitError(yaml.composer.ComposerError):
    """A file past one of this module's limits (not malformed, but refused) at ``mark``."""

    def __init__(self, problem: str, mark: yaml.Mark) -> None:
        super().__init__(None, None, problem, mark)


class _UniqueKeyLoader(yaml.SafeLoader):
    """``yaml.safe_load``, but a key given twice in one mapping is an error (plain YAML
    loading keeps the last value and loses the others silently), and nesting or alias
    expansion beyond the module's limits is refused where it happens (line, column)."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._alias_nodes = 0
        self._sizes: dict[int, int] = {}  # id(node) -> expanded size, for aliases
        self._open_anchors: list[str] = []  # anchors of the nodes being composed

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        """Count nesting and alias expansion before PyYAML recurses or shares nodes."""
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            if event.anchor in self._open_anchors:  # a value that contains itself
                raise _LimitError(
                    f"alias *{event.anchor} lies inside the node it names; expected an "
                    "alias to a finished node",
                    event.start_mark,
                )
            node = super().compose_node(parent, index)
            self._alias_nodes += self._expanded_size(node, event.start_mark)
            if self._alias_nodes > MAX_ALIAS_NODES:
                raise _LimitError(
                    f"aliases expand to more than {MAX_ALIAS_NODES} nodes; expected a file "
                    "without such nested aliases (write the values out)",
                    event.start_mark,
                )
            return node
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _LimitError(
                f"nesting deeper than {MAX_DEPTH} levels; expected a flatter file",
                event.start_mark,
            )
        self._open_anchors.append(getattr(event, "anchor", None))
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1
            self._open_anchors.pop()

    def _expanded_size(self, node: yaml.Node, mark: yaml.Mark) -> int:
        """Nodes in ``node`` with its aliases written out, without writing them out
        (memoised per node, so the cost is the file's size, not the expansion's)."""
        done = self._sizes
        stack: list[tuple[yaml.Node, bool]] = [(node, False)]
        open_: set[int] = set()  # a cycle is refused in compose_node; kept as a guard
        while stack:
            current, children_done = stack.pop()
            key = id(current)
            if key in done:
                continue
            children = _children(current)
            if children_done:
                open_.discard(key)
                done[key] = 1 + sum(done[id(c)] for c in children)
                if done[key] > MAX_ALIAS_NODES:  # stop early: the sum may be astronomic
                    done[key] = MAX_ALIAS_NODES + 1
                continue
            if key in open_:
                raise _LimitError("an alias refers to the node that contains it", mark)
            open_.add(key)
            stack.append((current, True))
            stack.extend((c, False) for c in children if id(c) not in done)
        return done[id(node)]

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


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def decode_utf8(raw: bytes, source: str) -> str:
    """``raw`` as UTF-8 text (a byte-order mark dropped), or ScenarioError naming the
    first byte that is not UTF-8 and its offset (a Latin-1 ``é`` is byte 0xe9)."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        bad = raw[exc.start : exc.start + 1].hex()
        raise ScenarioError(
            f"{source}: not UTF-8 text: byte 0x{bad} at offset {exc.start} (line {line}); "
            "expected a UTF-8 file (re-save it as UTF-8, e.g. iconv -f latin1 -t utf-8)"
        ) from None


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
        with path.open("rb") as f:
            raw = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise ScenarioError(
            f"{source}: larger than {MAX_FILE_BYTES} bytes; expected a {what} file of a few kB"
        )
    if b"\0" in raw:
        raise ScenarioError(f"{source}: not a text file (holds NUL bytes)")
    text = decode_utf8(raw, source)
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader
    except _LimitError as exc:
        raise ScenarioError(f"{source}: refused at {_yaml_message(exc)}") from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{source}: malformed YAML at {_yaml_message(exc)}") from None
    if data is None:
        raise ScenarioError(f"{source}: empty file, expected a {what} mapping")
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{source}: (top level): expected a mapping of {what} keys, got {type(data).__name__}"
        )
    return data
