"""No module reads another object's private attribute (issue 24).

A name with one leading underscore is an object's own business: another module that
reads it (``loop._outs``, ``nominal._data``) depends on internals that may change
under it. The count is over every ``x._name`` in anat_mj/ where ``x`` is not ``self``,
``cls`` or ``super()`` (e622b43 had 156, 149 of them between the batch and its stages),
and every ``from <another module> import _name``: the same read, made at import.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "anat_mj"

#: Documented public names that start with an underscore: os._exit is the documented
#: exit without cleanup (a sweep worker told to stop), not a private attribute.
PUBLIC = {"os._exit"}
#: Documented public attributes of that form on any object: a ctypes Structure's
#: ``_fields_`` (its layout, which the C-layout checks compare).
PUBLIC_ATTRIBUTES = {"_fields_"}


def private_reads(root: Path) -> list[str]:
    """``file:line expression`` for each read of another object's private attribute."""
    hits = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                hits += [
                    f"{path.relative_to(root)}:{node.lineno} {node.module}.{a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
                continue
            if not isinstance(node, ast.Attribute):
                continue
            if not node.attr.startswith("_") or node.attr.startswith("__"):
                continue
            if node.attr in PUBLIC_ATTRIBUTES:
                continue
            owner = node.value
            if isinstance(owner, ast.Name) and owner.id in ("self", "cls"):
                continue
            if isinstance(owner, ast.Call) and getattr(owner.func, "id", None) == "super":
                continue
            text = ast.unparse(node)
            if text not in PUBLIC:
                hits.append(f"{path.relative_to(root)}:{node.lineno} {text}")
    return hits


def test_the_counter_finds_a_private_read(tmp_path: Path) -> None:
    (tmp_path / "m.py").write_text("class A:\n    def f(self, b):\n        return b._x, self._y\n")
    (tmp_path / "n.py").write_text("from m import A, _hidden\nfrom m import __version__\n")
    assert private_reads(tmp_path) == ["m.py:3 b._x", "n.py:1 m._hidden"]


def test_no_module_reads_another_objects_private_attribute() -> None:
    assert private_reads(PACKAGE) == []
