"""Reading a task (or sweep) file's YAML safely: bounded in size, depth and values once the aliases
are expanded, duplicate keys refused; one ``TaskFileError`` line for anything else."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from hyperjump.models.display import cut, printable, shown
from hyperjump.problems.errors import TaskFileError
from hyperjump.problems.files import InputFileError, read_limited
from hyperjump.problems.messages import show

#: Largest task (or sweep) file read (bytes); the bundled tasks have a few kB.
MAX_FILE_BYTES = 1_000_000


#: Deepest nesting of mappings and lists in a task file (levels; the bundled tasks use 7).
MAX_YAML_DEPTH = 32


#: Most values (scalars, mappings, lists) a task file may hold once its aliases are expanded,
#: each use of an alias counting every value of its anchor (the bundled tasks hold ~600).
MAX_YAML_VALUES = 100_000


#: The tag PyYAML gives the merge key ``<<``.
_MERGE_TAG = "tag:yaml.org,2002:merge"


class UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, except that a repeated key in a mapping is an error. Merge keys
    (``<<: *defaults``) work as in PyYAML: a key written in the mapping overrides a merged
    one, which is not a repetition."""


def construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep=False):
    seen = set()
    for key_node, _ in node.value:
        if key_node.tag == _MERGE_TAG:
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            duplicate = key in seen
        except TypeError:  # an unhashable key: let PyYAML report it
            break
        if duplicate:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {shown(key)}", key_node.start_mark
            )
        seen.add(key)
    return loader.construct_mapping(node, deep)


class _StructureError(Exception):
    """A YAML document nested too deeply or expanding to too many values (at ``mark``)."""

    def __init__(self, mark: Any, message: str) -> None:
        super().__init__(message)
        self.mark = mark


def _check_structure(text: str) -> None:
    """Refuse a document nested deeper than ``MAX_YAML_DEPTH`` or holding, its aliases
    expanded, more than ``MAX_YAML_VALUES`` values, from PyYAML's event stream (no recursion,
    nothing built; a "billion laughs" document is refused at its first few kB)."""
    anchors: dict[str, int] = {}
    open_: list[list[Any]] = []  # per open mapping or list: [its anchor, its values so far]
    total = 0
    for event in yaml.parse(text, Loader=yaml.SafeLoader):
        if isinstance(event, yaml.MappingStartEvent | yaml.SequenceStartEvent):
            if len(open_) >= MAX_YAML_DEPTH:
                message = f"nested deeper than {MAX_YAML_DEPTH} levels"
                raise _StructureError(event.start_mark, message)
            open_.append([event.anchor, 1])
            continue
        if isinstance(event, yaml.MappingEndEvent | yaml.SequenceEndEvent):
            anchor, size = open_.pop()
        elif isinstance(event, yaml.ScalarEvent):
            anchor, size = event.anchor, 1
        elif isinstance(event, yaml.AliasEvent):
            anchor, size = None, anchors.get(event.anchor, 1)
        else:
            continue
        if anchor is not None:
            anchors[anchor] = size
        if open_:
            open_[-1][1] += size
            count = open_[-1][1]
        else:
            total += size
            count = total
        if count > MAX_YAML_VALUES:
            raise _StructureError(
                event.start_mark,
                f"the document expands to more than {MAX_YAML_VALUES} values (each use of an "
                "alias counts all the values of its anchor)",
            )


def read_yaml(path: Path, what: str = "task file") -> dict[str, Any]:
    """The YAML mapping of a file (``what`` names the kind of file in the messages).

    The file must be a regular file of at most ``MAX_FILE_BYTES``, UTF-8, one YAML document
    within ``MAX_YAML_DEPTH`` and ``MAX_YAML_VALUES`` (checked before anything is built)."""
    file = printable(str(path))
    try:
        raw = read_limited(path, MAX_FILE_BYTES)
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise TaskFileError(path, [f"{file}: cannot read the {what}: {reason}"]) from None
    except InputFileError as error:
        raise TaskFileError(path, [f"{file}: cannot read the {what}: {error}"]) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as error:
        raise TaskFileError(
            path, [f"{file}: cannot read the {what}: not UTF-8 text (byte {error.start})"]
        ) from None
    try:
        _check_structure(text)
        data = yaml.load(text, Loader=UniqueKeyLoader)  # a SafeLoader subclass
    except _StructureError as error:
        mark = error.mark
        raise TaskFileError(
            path, [f"{file}:{mark.line + 1}:{mark.column + 1}: not a task's YAML: {error}"]
        ) from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or str(error)
        problem = cut(printable(str(problem)), 200)
        raise TaskFileError(path, [f"{file}{where}: not valid YAML: {problem}"]) from None
    if not isinstance(data, dict):
        raise TaskFileError(
            path, [f"{file}: expected a mapping of keys at the top level, got {show(data)}"]
        )
    return data
