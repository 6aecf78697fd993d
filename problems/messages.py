"""The messages of a task file's errors: the file, the key path, the value shown safely, and what
was expected, from pydantic's validation errors and the schema's own descriptions."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import UnionType
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, Tag, ValidationError

from hyperjump.models.display import is_plain_key, shown
from hyperjump.problems import schema


def known_names(parameters: Mapping[Any, Any]) -> str:
    """The parameter names of a file, for a message (shown safely, at most 20)."""
    names = [render_path([k]) for k in list(parameters)[:21]]
    if len(names) > 20:
        names[20] = "..."
    return ", ".join(names) or "none"


def unknown_line(file: str, name: str, uses: Sequence[str], known: str) -> str:
    """One line for every use of the unknown name ``name`` (a deleted parameter, a typo)."""
    listed = ", ".join(uses[:3]) + (f" and {len(uses) - 3} more" if len(uses) > 3 else "")
    return (
        f"{file}: {render_path(['parameters', name])}: missing, but used by {listed} (the file's "
        f"parameters: {known})"
    )


def show(value: Any) -> str:
    """A value for a message: bounded and escaped (``models.display.shown``)."""
    return shown(value)


def render_path(parts: Sequence[Any]) -> str:
    """A key path: list indices in brackets, keys joined by dots; a key that is not a plain
    name is quoted and escaped (a newline, an ANSI escape), and cut."""
    out = ""
    for part in parts:
        if isinstance(part, int) and not isinstance(part, bool):
            out += f"[{part}]"
            continue
        text = part if isinstance(part, str) and is_plain_key(part) else shown(part, 40)
        out += f".{text}" if out else text
    return out or "(top level)"


def _locate(data: Any, loc: Sequence[Any]) -> tuple[list[Any], Any, bool]:
    """Follow a pydantic error location through the raw YAML data.

    Returns the key path as written in the file (discriminated-union tags dropped), the raw
    value there and whether it exists.
    """
    current, parts = data, []
    for k, elem in enumerate(loc):
        in_dict = isinstance(current, dict) and elem in current
        in_list = isinstance(current, list) and isinstance(elem, int) and 0 <= elem < len(current)
        if in_dict or in_list:
            parts.append(elem)
            current = current[elem]
        elif isinstance(current, dict) and current.get("type") == elem and k < len(loc) - 1:
            continue  # the tag of a discriminated union, not a key of the file
        elif elem in schema.HAND_TAGS and k < len(loc) - 1:
            continue  # the hand's kind (fingers listed or from a URDF)
        else:
            return [*parts, *loc[k:]], None, False
    return parts, current, True


def _strip(annotation: Any) -> Any:
    """Remove Annotated and Optional wrappers."""
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation = get_args(annotation)[0]
        elif origin in (Union, UnionType):
            members = [a for a in get_args(annotation) if a is not type(None)]
            if len(members) != 1:
                return annotation
            annotation = members[0]
        else:
            return annotation


def _tag(model: Any) -> Any:
    if get_origin(model) is Annotated:  # a member of a union with a callable discriminator
        tags = [m.tag for m in get_args(model)[1:] if isinstance(m, Tag)]
        return tags[0] if tags else None
    field = getattr(model, "model_fields", {}).get("type")
    return get_args(field.annotation)[0] if field is not None else None


def _is_model(annotation: Any) -> bool:
    return isinstance(annotation, type) and issubclass(annotation, BaseModel)


def _schema_at(loc: Sequence[Any], root: Any = None) -> tuple[Any, Any]:
    """The (annotation, FieldInfo) that a pydantic error location points at (None if lost),
    from the model ``root`` (default ``schema.TaskFile``)."""
    annotation, field = (schema.TaskFile if root is None else root), None
    for elem in loc:
        annotation = _strip(annotation)
        origin = get_origin(annotation)
        if origin in (Union, UnionType):
            annotation = next((m for m in get_args(annotation) if _tag(m) == elem), None)
        elif _is_model(annotation) and elem in annotation.model_fields:
            field = annotation.model_fields[elem]
            annotation = field.annotation
        elif origin is list and isinstance(elem, int):
            annotation = get_args(annotation)[0]
        elif origin is dict:
            annotation = get_args(annotation)[1]
        else:
            return None, None
        if annotation is None:
            return None, None
    return _strip(annotation), field


_TYPE_WORDS = {
    "float_type": "a number or an expression string",
    "float_parsing": "a number or an expression string",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "string_type": "a string",
    "list_type": "a list",
    "tuple_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
}


_COMPARISONS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}


def _expected(kind: str, message: str, ctx: Mapping[str, Any], description: str | None) -> str:
    about = f" ({description})" if description else ""
    if kind == "value_error":
        return message.removeprefix("Value error, ")
    if kind in _TYPE_WORDS:
        return f"expected {_TYPE_WORDS[kind]}{about}"
    if kind in _COMPARISONS:
        key, sign = _COMPARISONS[kind]
        return f"expected a value {sign} {ctx[key]}{about}"
    if kind == "too_short":
        return f"expected at least {ctx['min_length']} items, got {ctx['actual_length']}"
    if kind == "too_long":
        return f"expected at most {ctx['max_length']} items, got {ctx['actual_length']}"
    text = message.replace("Input should be", "expected")
    return text if text.startswith("expected") else f"expected a valid value: {text}"


def _format_error(
    error: Mapping[str, Any],
    data: Mapping[str, Any],
    file: str,
    parameters: dict[str, float],
    root: Any = None,
) -> str:
    loc, kind, ctx = tuple(error["loc"]), error["type"], error.get("ctx") or {}
    parts, raw, found = _locate(data, loc)
    annotation, field = _schema_at(loc, root)
    description = getattr(field, "description", None)
    if kind == "missing":
        return f"{file}: {render_path(parts)}: missing; expected {description or 'a value'}"
    if kind == "extra_forbidden":
        parent, _ = _schema_at(loc[:-1], root)
        allowed = ", ".join(parent.model_fields) if _is_model(parent) else "none"
        where = f"{file}: {render_path(parts)} = {show(raw)}"
        return f"{where}: unknown key; expected one of: {allowed}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        tags = ", ".join(repr(_tag(m)) for m in get_args(annotation)) if annotation else "?"
        key = render_path([*parts, "type"])
        if kind == "union_tag_not_found" or not isinstance(raw, dict) or "type" not in raw:
            return f"{file}: {key}: missing; expected one of {tags}"
        return f"{file}: {key} = {show(raw['type'])}: expected one of {tags}"
    shown = show(raw) if found else "(absent)"
    if isinstance(raw, str) and kind in _COMPARISONS:  # what the expression came to
        shown += f" (= {schema.evaluate_number(raw, parameters):.12g})"
    expected = _expected(kind, error["msg"], ctx, description)
    return f"{file}: {render_path(parts)} = {shown}: {expected}"


def format_errors(
    error: ValidationError,
    data: Mapping[str, Any],
    file: str,
    parameters: dict[str, float],
    root: Any = None,
) -> list[str]:
    """One line per pydantic error (file, key path, value, what was expected); ``root`` is the
    model that was validated (default ``schema.TaskFile``)."""
    lines: list[Any] = []  # a line, or the name of an unknown parameter
    unknown: dict[str, dict[str, Any]] = {}  # one line for every use of one unknown name
    for item in error.errors(include_url=False):
        cause = (item.get("ctx") or {}).get("error")
        if isinstance(cause, schema.UnknownParameterError):
            if cause.name not in unknown:
                unknown[cause.name] = {}
                lines.append(_UnknownName(cause.name))
            unknown[cause.name].setdefault(render_path(_locate(data, tuple(item["loc"]))[0]), item)
            continue
        line = _format_error(item, data, file, parameters, root)
        if line not in lines:
            lines.append(line)
    known = known_names(parameters)
    out = []
    for entry in lines:
        if isinstance(entry, _UnknownName):
            uses = unknown[entry.name]
            if len(uses) == 1:  # its own line says it best: the key, the value, the known names
                entry = _format_error(next(iter(uses.values())), data, file, parameters, root)
            else:
                entry = unknown_line(file, entry.name, list(uses), known)
        out.append(entry)
    return out


class _UnknownName(str):
    """A place in a list of message lines held for the uses of an unknown parameter."""

    @property
    def name(self) -> str:
        return str(self)
