"""The package layout (docs/architecture.md): a small top level, no import cycles among
modules or among packages (imports inside functions and under ``if TYPE_CHECKING:``
included) and nothing that points outside the repository."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "anat_mj"


def _module_name(path: Path, root: Path = ROOT) -> str:
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _imports(path: Path, modules: dict[str, Path], root: Path = ROOT) -> set[str]:
    """Every anat_mj module ``path`` imports, at any depth of the file (a function-level
    import hides a cycle only until that function runs), under ``if TYPE_CHECKING:``
    too (a type checker follows it, and the layers must hold for readers as well), and
    relative imports resolved."""
    found: set[str] = set()
    here = _module_name(path, root)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*parent, *([node.module] if node.module else [])])
            names = [f"{base}.{a.name}" for a in node.names] + [base]
        else:
            continue
        for name in names:
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name.startswith("anat_mj.") or name == "anat_mj":
                found.add(name)
    return found


def _module_graph() -> dict[str, set[str]]:
    """Module → the anat_mj modules it imports; the package root's lazy API names
    (anat_mj/__init__.py) only point into the package, so it is left out."""
    modules = _modules()
    graph = {m: _imports(p, modules) - {m} for m, p in modules.items() if m != "anat_mj"}
    return {m: {w for w in ws if w != "anat_mj"} for m, ws in graph.items()}


def _package(module: str) -> str:
    """The top-level part of anat_mj a module belongs to: a subpackage (``loop``) or a
    top-level module (``api``, ``errors``)."""
    return module.split(".")[1]


def _package_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Package → the packages its modules import (any subpackage, by its name)."""
    out: dict[str, set[str]] = {}
    for module, imported in graph.items():
        here = _package(module)
        edges = out.setdefault(here, set())
        for w in imported:
            there = _package(w)
            if there != here:
                edges.add(there)
    return out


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


def test_no_import_cycles_among_modules_even_through_function_level_imports():
    assert _cycles(_module_graph()) == []


def test_no_import_cycles_among_packages():
    """The top-level packages (config, model, plant, faults, observers, fdi, ftc,
    control, loop, record, analysis, task, sweeps, cli, any new one) and modules (api,
    errors) form layers: no package imports, at any depth, one that imports it back."""
    graph = _package_graph(_module_graph())
    assert {"config", "loop", "ftc", "api"} <= set(graph)
    assert _cycles(graph) == []


def test_config_imports_nothing_of_the_loop():
    """config/ parses the schema; the checks against the robot are the loop's."""
    graph = _package_graph(_module_graph())
    assert "loop" not in graph["config"]


def test_the_checker_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_the_imports_seen_include_type_checking_and_relative_ones(tmp_path):
    package = tmp_path / "anat_mj" / "pkg"
    package.mkdir(parents=True)
    source = package / "mod.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from anat_mj.a import X\n"
        "from . import sibling\nfrom ..b import Y\n"
        "def f():\n    import anat_mj.c.d\n"
    )
    names = ["anat_mj.a", "anat_mj.pkg.sibling", "anat_mj.b", "anat_mj.c", "anat_mj.pkg.mod"]
    found = _imports(source, {m: Path() for m in names}, root=tmp_path)
    assert found == {"anat_mj.a", "anat_mj.pkg.sibling", "anat_mj.b", "anat_mj.c"}


def test_the_package_graph_joins_modules_by_their_top_level_package():
    graph = {
        "anat_mj.x.a": {"anat_mj.x.b", "anat_mj.y.c"},
        "anat_mj.x.b": set(),
        "anat_mj.y.c": {"anat_mj.stages.contract", "anat_mj.errors"},
        "anat_mj.errors": set(),
    }
    assert _package_graph(graph) == {"x": {"y"}, "y": {"stages", "errors"}, "errors": set()}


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
