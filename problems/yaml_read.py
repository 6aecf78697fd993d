"""Reading a task (or sweep) file's YAML safely: bounded in size, depth and values once the aliases
are expanded, duplicate keys refused; one ``TaskFileError`` line for anything else."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

from hyperjump.models.display import cut, printable, shown
from hyperjump.problems.errors import TaskFileError
from hyperjump.problems.files import InputFileError, read_limited
from hyperjump.problems.messages import render_path, show

#: Largest task (or sweep) file read (bytes); the bundled tasks have a few kB.
MAX_FILE_BYTES = 1_000_000


#: Deepest nesting of mappings and lists in a task file (levels; the bundled tasks use 7).
MAX_YAML_DEPTH = 32


#: Most values (scalars, mappings, lists) a task file may hold once its aliases are expanded,
#: each use of an alias counting every value of its anchor (the bundled tasks hold ~600).
MAX_YAML_VALUES = 100_000


#: The tag PyYAML gives the merge key ``<<``.
_MERGE_TAG = "tag:yaml.org,2002:merge"


#: The prefix of the standard YAML tags (``!!int`` is ``tag:yaml.org,2002:int``).
_STANDARD = "tag:yaml.org,2002:"


#: Per standard tag the safe loader builds: the kind of node it takes and what its value must
#: be, for a message (``{digits}``: the longest decimal integer Python converts).
_TAG_VALUES = {
    "int": (
        yaml.ScalarNode,
        "an integer (e.g. 1000, -3, 0x3e8, 0o17, 0b101) of at most {digits} digits",
    ),
    "float": (yaml.ScalarNode, "a number (e.g. 1, -2.5, 1e3, .inf)"),
    "bool": (yaml.ScalarNode, "true or false (or yes, no, on, off)"),
    "timestamp": (
        yaml.ScalarNode,
        "a real date, or date and time (e.g. 2001-12-14 or 2001-12-14T21:59:43.10-05:00)",
    ),
    "binary": (yaml.ScalarNode, "base64 data"),
    "null": (yaml.ScalarNode, "null, ~ or nothing"),
    "str": (yaml.ScalarNode, "a string"),
    "map": (yaml.MappingNode, "a mapping"),
    "set": (yaml.MappingNode, "a mapping of keys without values (? key)"),
    "seq": (yaml.SequenceNode, "a list"),
    "omap": (yaml.SequenceNode, "a list of one-key mappings"),
    "pairs": (yaml.SequenceNode, "a list of one-key mappings"),
}


#: The kinds of YAML node, for a message.
_KINDS = {yaml.ScalarNode: "a scalar", yaml.MappingNode: "a mapping", yaml.SequenceNode: "a list"}


#: What PyYAML's constructors raise on a value they cannot build (``!!int 1e3`` a ValueError,
#: ``!!bool maybe`` a KeyError, ``!!timestamp x`` an AttributeError, ``!!map [1]`` a TypeError).
_CONSTRUCTION_ERRORS = (
    yaml.YAMLError,
    ValueError,
    TypeError,
    LookupError,
    AttributeError,
    ArithmeticError,
)


class _NodeError(Exception):
    """The YAML node ``node`` could not be built into a value (``cause`` says why)."""

    def __init__(self, node: yaml.Node, cause: Exception) -> None:
        super().__init__(str(cause))
        self.node = node
        self.cause = cause


class _Guarded:
    """The rest of the construction of ``node`` (PyYAML fills a list or a set after the first
    pass over the document), an error in it tied to ``node``."""

    def __init__(self, steps: Iterator[Any], node: yaml.Node) -> None:
        self._steps = steps
        self._node = node

    def __iter__(self) -> _Guarded:
        return self

    def __next__(self) -> Any:
        try:
            return next(self._steps)
        except _CONSTRUCTION_ERRORS as error:
            raise _NodeError(self._node, error) from None


class UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, except that a repeated key in a mapping is an error and that a
    value that cannot be built (``!!int 1e3``, an unknown tag) raises ``_NodeError`` with its
    node. Merge keys (``<<: *defaults``) work as in PyYAML: a key written in the mapping
    overrides a merged one, which is not a repetition."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        #: The scalar nodes whose tag is written in the file (the others' tags are implied).
        self.tagged: set[yaml.Node] = set()

    def compose_scalar_node(self, anchor: str | None) -> yaml.ScalarNode:
        written = self.peek_event().tag not in (None, "!")
        node = super().compose_scalar_node(anchor)
        if written:
            self.tagged.add(node)
        return node

    def construct_object(self, node: yaml.Node, deep: bool = False) -> Any:
        pending = len(self.state_generators)
        try:
            data = super().construct_object(node, deep=deep)
        except _CONSTRUCTION_ERRORS as error:
            raise _NodeError(node, error) from None
        # The rest of this node's construction, if PyYAML left it for later, is the last one
        # queued (those of the values inside it are queued, and guarded, before it).
        queued = self.state_generators
        if len(queued) > pending and not isinstance(queued[-1], _Guarded):
            queued[-1] = _Guarded(queued[-1], node)
        return data


def _construct_unique_mapping(
    loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False
) -> dict[Any, Any]:
    """A mapping node's dict, refusing a key written twice (a merged key is not a repetition)."""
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


UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


def _where(root: yaml.Node, target: yaml.Node) -> str:
    """Where ``target`` first appears in the document ``root``: its key path, or "a key of"
    the path of the mapping whose key it is (or is inside); "(somewhere)" if it is not in
    ``root``, which a node being built always is."""
    stack: list[tuple[yaml.Node, list[Any], bool]] = [(root, [], False)]
    seen: set[int] = set()
    while stack:
        node, path, in_key = stack.pop()
        if node is target:
            return f"a key of {render_path(path)}" if in_key else render_path(path)
        if id(node) in seen:  # an alias: its anchor was searched
            continue
        seen.add(id(node))
        children: list[tuple[yaml.Node, list[Any], bool]] = []
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                name = key.value if isinstance(key, yaml.ScalarNode) else "?"
                children += [(key, path, True), (value, [*path, name], in_key)]
        elif isinstance(node, yaml.SequenceNode):
            children = [(item, [*path, i], in_key) for i, item in enumerate(node.value)]
        stack.extend(reversed(children))  # in the order of the document
    return "(somewhere)"


def _tag_name(tag: str) -> str:
    """A tag as it is written: ``!!int`` for a standard one, ``!foo`` for a local one."""
    if tag.startswith(_STANDARD):
        return "!!" + tag.removeprefix(_STANDARD)
    return tag if tag.startswith("!") else f"!<{tag}>"


def _node_line(
    file: str, text: str, root: yaml.Node, error: _NodeError, loader: UniqueKeyLoader
) -> str:
    """The message of a value that could not be built: the file, the line and column, the key
    path, the value as written and what the tag expects."""
    node, cause = error.node, error.cause
    mark = getattr(cause, "problem_mark", None) or node.start_mark
    place = f"{file}:{mark.line + 1}:{mark.column + 1}: {_where(root, node)}"
    written = text[node.start_mark.index : node.end_mark.index].strip()
    head = f"{place} = {cut(printable(written))}"
    tag = cut(printable(_tag_name(node.tag)), 60)
    implied = isinstance(node, yaml.ScalarNode) and node not in loader.tagged
    if node.tag not in loader.yaml_constructors:
        unread = (
            f"YAML reads this plain value as {tag}, which is not read here; quote it to make it "
            "a string"
            if implied
            else f"the tag {tag} is not read here"
        )
        return (
            f"{head}: {unread}; expected a value without a tag or with a standard one (!!str, "
            "!!int, !!float, !!bool, !!null, !!map, !!seq)"
        )
    kind, value = _TAG_VALUES.get(node.tag.removeprefix(_STANDARD), (None, ""))
    value = value.format(digits=sys.get_int_max_str_digits())
    if kind is not None and not isinstance(node, kind):
        return f"{head}: expected {value} for {tag}, found {_KINDS[type(node)]}"
    if kind is yaml.ScalarNode:
        source = f"YAML reads this plain value as {tag}; quote it to make it a string"
        return f"{head}: expected {value} ({source if implied else 'the tag ' + tag})"
    problem = getattr(cause, "problem", None) or str(cause)
    return f"{place}: not valid YAML: {cut(printable(str(problem)), 200)}"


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
        loader = UniqueKeyLoader(text)
        try:
            root = loader.get_single_node()
            data = None if root is None else loader.construct_document(root)
        finally:
            loader.dispose()
    except _NodeError as error:
        raise TaskFileError(path, [_node_line(file, text, root, error, loader)]) from None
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
