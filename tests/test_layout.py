"""The package layout (docs/architecture.md): a small top level, no import cycles (imports
inside functions included) and nothing that points outside the repository."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "anat_mj"


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """Every anat_mj module ``path`` imports, at any depth of the file (a function-level
    import hides a cycle only until that function runs)."""
    found: set[str] = set()
    tree = ast.parse(path.read_text())
    for block in ast.walk(tree):
        # imports only a type checker follows are never executed
        if isinstance(block, ast.If) and ast.unparse(block.test) == "TYPE_CHECKING":
            block.body = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{a.name}" for a in node.names] + [node.module]
        else:
            continue
        for name in names:
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name.startswith("anat_mj.") or name == "anat_mj":
                found.add(name)
    return found


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_top_level_has_at_most_three_modules():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(top) <= 3, top


def test_no_import_cycles_even_through_function_level_imports():
    modules = _modules()
    graph = {m: _imports(p, modules) - {m} for m, p in modules.items()}
    # the package root's lazy API names only point into the package: leave it out
    graph = {m: {w for w in ws if w != "anat_mj"} for m, ws in graph.items()}
    assert _cycles(graph) == []


def test_the_checker_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_file_points_outside_the_repository():
    # written in pieces so that this file does not match itself
    pattern = re.compile("|".join([r"\.\./" + "shared", "/" + "work/", "seeds/" + "000_"]))
    offenders = [
        str(p.relative_to(ROOT))
        for folder in ("anat_mj", "tests", "benchmarks", "docs", "scenarios", "models")
        for p in (ROOT / folder).rglob("*")
        if p.is_file() and p.suffix in {".py", ".md", ".yaml"} and pattern.search(p.read_text())
    ]
    assert offenders == []


def test_residual_spec_validates_and_is_frozen():
    import dataclasses

    import numpy as np
    import pytest

    from anat_mj.errors import ScenarioError
    from anat_mj.stages import ResidualSpec

    spec = ResidualSpec(("a", "b"), np.eye(2), "sensor")
    assert spec.signature.dtype == bool and not spec.signature.flags.writeable
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.isolates = "actuator"
    with pytest.raises(ScenarioError, match=r"expected shape \(2, n\).*got \(3, 2\)"):
        ResidualSpec(("a", "b"), np.eye(3, 2), "sensor")
    with pytest.raises(ScenarioError, match="expected unique strings"):
        ResidualSpec(("a", "a"), np.eye(2), "sensor")
    with pytest.raises(ScenarioError, match="got 'motor'"):
        ResidualSpec(("a", "b"), np.eye(2), "motor")


def test_stage_parameter_checks_raise_the_one_parameter_error():
    import pytest

    from anat_mj.config.params import ParameterError
    from anat_mj.control import CONTROLLERS
    from anat_mj.fdi import DETECTORS
    from anat_mj.observers import OBSERVERS

    bad = [
        lambda: OBSERVERS["hgo"](substeps=0),
        lambda: OBSERVERS["momentum"](gain=[True, 1.0]),
        lambda: OBSERVERS["stw_tosmo"](scheme="abc"),
        lambda: DETECTORS["threshold"](threshold=1.0, persistence=-1.0),
        lambda: CONTROLLERS["pd"](fhat_source=3),
        lambda: CONTROLLERS["smc_ftc"](lam=-1.0),
    ]
    for make in bad:
        with pytest.raises(ParameterError, match="expected"):
            make()
