"""A source file's import statements, read by Python's own parser: the reference the layer
checks (``tests/test_layers.py``) and the kernel-cache key's reader (``tests/test_compiled.py``)
are held to."""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path


def import_statements(path: Path, module: str) -> Iterator[tuple[int, str, list[str]]]:
    """(line, module, names) of every import in the file of ``module`` (a dotted name), at any
    depth, relative ones made absolute: ``import a.b`` is (line, "a.b", []), ``from .c import
    d, e`` is (line, "<the file's package>.c", ["d", "e"])."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, []
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            yield node.lineno, base, [alias.name for alias in node.names]
