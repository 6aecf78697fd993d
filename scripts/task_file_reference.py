"""Write docs/task-file.md, the reference of every key of a task file, from the schema itself
(``problems.schema.TaskFile``), so that the page cannot drift from what the loader accepts.

    python scripts/task_file_reference.py            # rewrite docs/task-file.md
    python scripts/task_file_reference.py --check    # exit 1 when the page is out of date

``tests/test_docs.py`` runs the check.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from hyperjump.models.expression import CONSTANTS, FUNCTIONS
from hyperjump.problems import schema

PAGE = Path(__file__).resolve().parent.parent / "docs" / "task-file.md"

INTRODUCTION = """\
# Task file reference

Generated from the schema by `python scripts/task_file_reference.py`; do not edit by hand.

A task file is YAML, read strictly: an unknown key, a wrong type, a missing key or a value out
of range is an error that names the file, the key path, the value and what was expected (exit
code 1). Units are SI (m, rad, s); quaternions are (w, x, y, z) of unit norm; a pose `T_ab` is
the pose of frame b in frame a. Every number may also be an expression string over the file's
`parameters` (evaluated in order, each may use the earlier ones), the constants {constants}
and the functions {functions} with `+ - * / **` and parentheses (parsed,
never `eval`'d), for example `radius: 0.8*r_o` or `angle: -pi/2`. A YAML
alias (`*name`) may repeat an anchored block. `hyperjump plan TASK.yaml --set NAME=VALUE`
replaces a parameter before anything is evaluated.

The sections below follow the file from its top level; *required* keys have no default.
"""


def _anchor(name: str) -> str:
    return name.lower()


def _ref_name(ref: str) -> str:
    return ref.rsplit("/", 1)[-1]


def _bounds(node: dict[str, Any]) -> str:
    parts = []
    for key, symbol in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
        if key in node:
            parts.append(f"{symbol} {node[key]:g}")
    for key, symbol in (("exclusiveMinimum", ">"), ("minimum", ">="), ("maximum", "<=")):
        if key in node:
            parts.append(f"{symbol} {node[key]:g}")
    return (" " + ", ".join(parts)) if parts else ""


def type_text(node: dict[str, Any], defs: dict[str, Any], default: Any = None) -> str:
    """A short Markdown rendering of a JSON-schema node's type."""
    if "$ref" in node:
        name = _ref_name(node["$ref"])
        target = defs[name]
        if "enum" in target:
            return " \\| ".join(f"`{v}`" for v in target["enum"])
        return f"[{name}](#{_anchor(name)})"
    if "discriminator" in node:
        mapping = node["discriminator"]["mapping"]
        key = node["discriminator"]["propertyName"]
        options = ", ".join(
            f"`{value}` [{_ref_name(ref)}](#{_anchor(_ref_name(ref))})"
            for value, ref in mapping.items()
        )
        return f"a mapping whose `{key}` is one of: {options}"
    if "oneOf" in node:  # a union chosen from the value (the hand: listed or from a URDF)
        return " or ".join(type_text(o, defs, default) for o in node["oneOf"])
    if "anyOf" in node:
        options = [o for o in node["anyOf"] if o.get("type") != "null"]
        texts = [type_text(o, defs, default) for o in options]
        text = " or ".join(texts)
        return text + (" or null" if len(options) < len(node["anyOf"]) else "")
    if "const" in node:
        return f"`{node['const']}`"
    if "enum" in node:
        return " \\| ".join(f"`{v}`" for v in node["enum"])
    kind = node.get("type")
    if kind == "array":
        item = type_text(node.get("items", {}), defs)
        low, high = node.get("minItems"), node.get("maxItems")
        if low is not None and low == high:
            return f"a list of {low}: {item}"
        if low:
            return f"a list (at least {low}) of {item}"
        return f"a list of {item}"
    if kind == "object":
        values = node.get("additionalProperties")
        if isinstance(values, dict):
            return f"a mapping name → {type_text(values, defs)}"
        return "a mapping"
    if kind in ("number", "string", "boolean"):
        return kind + _bounds(node)
    if kind == "integer" or (isinstance(default, int) and not isinstance(default, bool)):
        return "integer" + _bounds(node)
    return "any" + _bounds(node)


def _default_text(value: Any) -> str:
    return f"`{json.dumps(value)}`"


def _docstring(text: str | None) -> str:
    if not text:
        return ""
    return " ".join(text.split()).replace("``", "`")


def render() -> str:
    """The whole page (Markdown)."""
    root = schema.TaskFile.model_json_schema()
    defs: dict[str, Any] = root.get("$defs", {})
    order: list[str] = []
    queue: list[tuple[str, dict[str, Any]]] = [("TaskFile", root)]
    seen = {"TaskFile"}
    out = [
        INTRODUCTION.format(
            constants=", ".join(f"`{name}`" for name in CONSTANTS),
            functions=", ".join(f"`{name}`" for name in FUNCTIONS),
        )
    ]
    while queue:
        name, node = queue.pop(0)
        order.append(name)
        if name == "TaskFile":
            out.append("\n## The top level\n")
        else:
            out.append(f'\n<a id="{_anchor(name)}"></a>\n## {name}\n')
        description = _docstring(node.get("description"))
        if description:
            out.append(f"\n{description}\n")
        required = set(node.get("required", []))
        out.append("\n| key | type | default | meaning |\n|---|---|---|---|\n")
        for key, prop in node.get("properties", {}).items():
            default = prop.get("default")
            text = type_text(prop, defs, default)
            given = "*required*" if key in required else _default_text(default)
            if key not in required and "default" not in prop:
                given = "see meaning"
            meaning = _docstring(prop.get("description"))
            out.append(f"| `{key}` | {text} | {given} | {meaning} |\n")
            for ref in _refs(prop):
                if ref not in seen and "enum" not in defs[ref]:
                    seen.add(ref)
                    queue.append((ref, defs[ref]))
    return "".join(out)


def _refs(node: Any) -> list[str]:
    """Every ``$ref`` under a node, in order."""
    found: list[str] = []
    if isinstance(node, dict):
        if "$ref" in node:
            found.append(_ref_name(node["$ref"]))
        for key, value in node.items():
            if key != "discriminator":
                found += _refs(value)
    elif isinstance(node, list):
        for value in node:
            found += _refs(value)
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when the page is stale")
    args = parser.parse_args(argv)
    page = render()
    if args.check:
        if not PAGE.exists() or PAGE.read_text() != page:
            print(f"{PAGE} is out of date: run python scripts/task_file_reference.py")
            return 1
        return 0
    PAGE.write_text(page)
    return 0


if __name__ == "__main__":
    sys.exit(main())
