"""The layers run one way (docs/design.md, "Layers"): every import of every module of the
package, at module level or inside a function, is checked against the layer table."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import hyperjump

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
    """(line, module) of every import in the file, relative ones made absolute."""
    module = module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.extend((node.lineno, alias.name) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            found.append((node.lineno, base))
            if base in ("hyperjump", "hyperjump.planner"):  # ``from hyperjump.planner import app``
                found.extend((node.lineno, f"{base}.{alias.name}") for alias in node.names)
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
