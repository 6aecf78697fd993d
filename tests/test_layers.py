"""The layers run one way (docs/design.md, "Layers"): every import of every module of the
package, at module level or inside a function, is checked against the layer table; and no
modules import each other, through any chain of imports (a cycle hides which one builds on
the other)."""

from __future__ import annotations

from pathlib import Path

import pytest

import hyperjump
from tests.imports import import_statements

#: The package's source: the folders are its subpackages.
ROOT = Path(hyperjump.__file__).resolve().parent

#: The layers, lowest first: a module may import its own layer and the ones before it.
LAYERS = ("models", "problems", "planner", "app", "cli")

#: Third-party packages a layer may not import (nor may any layer below it): what the layer
#: table of docs/design.md gives to the layers above.
FORBIDDEN = {
    "models": {"pydantic", "yaml", "yourdfpy", "ompl"},
    "problems": {"ompl"},
    "planner": {"matplotlib", "ray", "tqdm", "pyarrow", "mujoco", "playwright"},
}


def layer_of(module: str) -> str | None:
    """The layer of a module of ``hyperjump`` (a dotted name), None for the top level."""
    parts = module.split(".")
    if len(parts) < 2:
        return None
    if parts[1] == "planner" and len(parts) > 2 and parts[2] == "app":
        return "app"
    return parts[1] if parts[1] in LAYERS else None


def module_name(path: Path) -> str:
    relative = path.relative_to(ROOT).with_suffix("")
    parts = [part for part in relative.parts if part != "__init__"]
    return ".".join(["hyperjump", *parts])


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of every import in the file (``tests.imports.import_statements``)."""
    found = []
    for line, base, names in import_statements(path, module_name(path)):
        found.append((line, base))
        if base in ("hyperjump", "hyperjump.planner"):  # ``from hyperjump.planner import app``
            found.extend((line, f"{base}.{name}") for name in names)
    return found


def package_files() -> list[Path]:
    files = [ROOT / "cli.py"]
    for folder in ("models", "problems", "planner"):
        files.extend(sorted((ROOT / folder).rglob("*.py")))
    return files


def violations(path: Path) -> list[str]:
    layer = layer_of(module_name(path))
    assert layer is not None, path
    rank = LAYERS.index(layer)
    banned = set().union(*(FORBIDDEN.get(lower, set()) for lower in LAYERS[rank:]))
    found = []
    for line, target in imports(path):
        where = f"{path.relative_to(ROOT)}:{line} ({layer})"
        if target.startswith("hyperjump."):
            other = layer_of(target)
            if other is not None and LAYERS.index(other) > rank:
                found.append(f"{where} imports {target} ({other})")
        elif target.split(".")[0] in banned:
            found.append(f"{where} imports {target}, which belongs to a layer above")
    return found


@pytest.mark.parametrize("path", package_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_import_runs_down_the_layers(path):
    assert violations(path) == []


def test_the_check_finds_an_import_against_the_layers(tmp_path, monkeypatch):
    # A models module that imports the planner, and a planning module that imports the
    # application and matplotlib: each one is reported, with its line.
    import tests.test_layers as layers

    (tmp_path / "models").mkdir()
    (tmp_path / "planner" / "search").mkdir(parents=True)
    bad_model = tmp_path / "models" / "bad.py"
    bad_model.write_text("def f():\n    from hyperjump.planner.plan import Plan\n")
    bad_planner = tmp_path / "planner" / "search" / "bad.py"
    bad_planner.write_text(
        "from ..app import commands\nimport matplotlib.pyplot as plt\n"
        "from hyperjump.models import se3\n"
    )
    monkeypatch.setattr(layers, "ROOT", tmp_path)
    assert layers.violations(bad_model) == [
        "models/bad.py:2 (models) imports hyperjump.planner.plan (planner)"
    ]
    assert layers.violations(bad_planner) == [
        "planner/search/bad.py:1 (planner) imports hyperjump.planner.app (app)",
        "planner/search/bad.py:2 (planner) imports matplotlib.pyplot, which belongs to a layer "
        "above",
    ]


def module_imports(path: Path, modules: set[str]) -> set[str]:
    """The modules of ``modules`` that the file imports (``from a import b`` is a.b when that is
    a module), less its own packages, which always load before it."""
    name = module_name(path)
    found = set()
    for _, base, names in import_statements(path, name):
        subs = [sub for sub in (f"{base}.{alias}" for alias in names) if sub in modules]
        targets = subs if names and len(subs) == len(names) else [base, *subs]
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name and not name.startswith(target + "."):
                found.add(target)
    return found


def import_cycles(files: list[Path]) -> list[list[str]]:
    """Every set of modules that import each other through a chain of imports (the strongly
    connected components of more than one module, Tarjan), sorted."""
    names = {module_name(path): path for path in files}
    graph = {name: module_imports(path, set(names)) for name, path in names.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for name in sorted(graph):
        if name not in index:
            visit(name)
    return sorted(cycles)


def test_no_modules_import_each_other():
    assert import_cycles(package_files()) == []


def test_the_cycle_check_finds_modules_that_import_each_other(tmp_path, monkeypatch):
    # a -> b -> c -> a (c's import inside a function) is one cycle; d imports its own package
    # and a, which is no cycle
    import tests.test_layers as layers

    search = tmp_path / "planner" / "search"
    search.mkdir(parents=True)
    (tmp_path / "planner" / "__init__.py").write_text("from hyperjump.planner.search import d\n")
    (search / "__init__.py").write_text("")
    (search / "a.py").write_text("from hyperjump.planner.search import b\n")
    (search / "b.py").write_text("from .c import f\n")
    (search / "c.py").write_text("def f():\n    from hyperjump.planner.search.a import x\n")
    (search / "d.py").write_text("import hyperjump.planner\nfrom . import a\n")
    monkeypatch.setattr(layers, "ROOT", tmp_path)
    files = sorted((tmp_path / "planner").rglob("*.py"))
    assert layers.import_cycles(files) == [
        ["hyperjump.planner.search.a", "hyperjump.planner.search.b", "hyperjump.planner.search.c"]
    ]
