"""YAML task file -> ``Problem``: read, evaluate the parameters, validate against the schema,
build the ``models`` objects and solve the initial grasp.

``load(path, overrides)`` raises ``TaskFileError`` for a file that cannot be read or does not
follow the schema (one line per problem: the file, the key path, the value, what was
expected) and ``InfeasibleTaskError`` for a well-formed task whose initial grasp does not close.

The initial grasp: a finger that gives contact coordinates φ gets its joints θ from
``T_PF(θ) = T_PO · T_FO(φ)^{-1}`` (Gauss-Newton on the chain's body Jacobian, from its
``joints`` guess or zeros); a finger that gives joints gets φ from
``models.contact.solve_contact_coordinates`` (started from the best pair of a grid of points
on the two legal patches). Then every finger's object pose ``T_ei`` (eq. 30) must match the
file's ``T_PO`` and the closure residual (eq. 35) must be zero, both within ``CLOSURE_TOL``.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import MappingProxyType, UnionType
from typing import Annotated, Any, Union, get_args, get_origin

import casadi as ca
import numpy as np
import yaml
from pydantic import BaseModel, Tag, ValidationError

from hyperjump.models import geometry, se3
from hyperjump.models.bounds import MAX_MAGNITUDE
from hyperjump.models.chain import Chain, Joint, JointType
from hyperjump.models.contact import contact_guess, contact_transform, solve_contact_coordinates
from hyperjump.models.display import cut, is_plain_key, printable, shown
from hyperjump.models.expression import ExpressionError, evaluate
from hyperjump.models.files import InputFileError, read_limited, same_file
from hyperjump.models.limits import Patch
from hyperjump.models.reach import Reach, nearest_point, reach
from hyperjump.models.surface import (
    Cylinder,
    Ellipsoid,
    ParametricSurface,
    Plane,
    Sphere,
    Torus,
)
from hyperjump.models.surface_mesh import surface_shape
from hyperjump.models.system import Finger, GraspedSystem
from hyperjump.models.tolerances import CLOSURE_TOL, GOAL_TOL
from hyperjump.problems import schema, urdf
from hyperjump.problems.errors import InfeasibleTaskError, TaskFileError
from hyperjump.problems.goals import Goal, OrientGoal, PoseGoal, RotateGoal, WaypointsGoal
from hyperjump.problems.problem import OBJECT_BODY, CollisionBody, PlannerSettings, Problem

#: Without ``joint_acceleration_limits`` a joint may reach its velocity limit in this time (s).
DEFAULT_ACCELERATION_TIME = 0.1

logger = logging.getLogger(__name__)

#: Largest task (or sweep) file read (bytes); the bundled tasks have a few kB.
MAX_FILE_BYTES = 1_000_000

#: Deepest nesting of mappings and lists in a task file (levels; the bundled tasks use 7).
MAX_YAML_DEPTH = 32

#: Most values (scalars, mappings, lists) a task file may hold once its aliases are expanded,
#: each use of an alias counting every value of its anchor (the bundled tasks hold ~600).
MAX_YAML_VALUES = 100_000

#: The tag PyYAML gives the merge key ``<<``.
_MERGE_TAG = "tag:yaml.org,2002:merge"

_LINK_NAME = re.compile(r"_link\d+$")


# ---------------------------------------------------------------------------- public


def load(path: str | Path, overrides: Mapping[str, float] | None = None) -> Problem:
    """Load a task file.

    Parameters
    ----------
    path
        The YAML task file.
    overrides
        Parameter values that replace the file's before anything is evaluated (numbers or
        expression strings); each must name a parameter of the file.

    Returns
    -------
    Problem

    Raises
    ------
    TaskFileError
        The file cannot be read, is not YAML, or does not follow the schema.
    InfeasibleTaskError
        The initial grasp does not close: the message names each finger that is off and by
        how much (m, rad).
    """
    path = Path(path)
    file = printable(str(path))
    data = _read(path)
    parameters = _evaluate_parameters(data.get("parameters"), overrides or {}, file)
    try:
        spec = schema.TaskFile.model_validate(
            {**data, "parameters": parameters}, context={"parameters": parameters}
        )
    except ValidationError as error:
        raise TaskFileError(path, _format_errors(error, data, file, parameters)) from None
    lines = _cross_check(spec, file)
    if lines:
        raise TaskFileError(path, lines)
    hand = None
    if isinstance(spec.hand, schema.UrdfHandSpec):
        hand = urdf.read_hand(spec.hand, path)
        lines = _cross_check(spec, file, hand)
        if lines:
            raise TaskFileError(path, lines)
    return _Builder(spec, path, parameters, hand).build()


# ---------------------------------------------------------------------------- reading


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, except that a repeated key in a mapping is an error. Merge keys
    (``<<: *defaults``) work as in PyYAML: a key written in the mapping overrides a merged
    one, which is not a repetition."""


def _construct_unique_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep=False):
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


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_unique_mapping
)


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


def _read(path: Path, what: str = "task file") -> dict[str, Any]:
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
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass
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
            path, [f"{file}: expected a mapping of keys at the top level, got {_show(data)}"]
        )
    return data


def _evaluate_parameters(raw: Any, overrides: Mapping[str, Any], file: str) -> dict[str, float]:
    """The parameter values in file order, each an expression over the earlier ones; an
    override replaces the file's value before it is evaluated."""
    raw = {} if raw is None else raw
    if not isinstance(raw, dict):
        raise TaskFileError(
            file,
            [f"{file}: parameters = {_show(raw)}: expected a mapping name -> number or expression"],
        )
    lines = []
    known = _known(raw)
    for name, value in overrides.items():
        if name not in raw:
            lines.append(
                f"{file}: {_render(['parameters', name])} = {_show(value)} (override): unknown "
                f"parameter; expected one of the file's parameters: {known}"
            )
    values: dict[str, float] = {}
    failed: set[Any] = set()  # parameters reported: a use of one is not reported again
    unknown: dict[str, list[str]] = {}  # an unknown name -> the parameters that use it
    single: dict[str, str] = {}  # an unknown name -> the line of its only use
    for name, value in raw.items():
        key = _render(["parameters", name])
        problem = schema.parameter_name_problem(name)
        if problem is not None:
            lines.append(f"{file}: {key}: {problem}")
            failed.add(name)
            continue
        source, note = (overrides[name], " (override)") if name in overrides else (value, "")
        try:
            number = schema.evaluate_number(source, values)
        except schema.UnknownParameterError as error:
            failed.add(name)
            if error.name in failed:
                continue  # the cause is reported
            if error.name in raw:
                lines.append(
                    f"{file}: {key} = {_show(source)}{note}: unknown name {shown(error.name)} "
                    "here (it is defined later); expected an expression over the parameters "
                    "before it"
                )
            else:
                unknown.setdefault(error.name, []).append(key)
                single.setdefault(error.name, f"{file}: {key} = {_show(source)}{note}: {error}")
            continue
        except ValueError as error:
            lines.append(f"{file}: {key} = {_show(source)}{note}: {error}")
            failed.add(name)
            continue
        if not isinstance(number, float):
            lines.append(
                f"{file}: {key} = {_show(source)}{note}: expected a number or an expression string"
            )
            failed.add(name)
            continue
        values[name] = number
    lines += [
        single[name] if len(uses) == 1 else _unknown_line(file, name, uses, known)
        for name, uses in unknown.items()
    ]
    if lines:
        raise TaskFileError(file, lines)
    return values


def _known(parameters: Mapping[Any, Any]) -> str:
    """The parameter names of a file, for a message (shown safely, at most 20)."""
    names = [_render([k]) for k in list(parameters)[:21]]
    if len(names) > 20:
        names[20] = "..."
    return ", ".join(names) or "none"


def _unknown_line(file: str, name: str, uses: Sequence[str], known: str) -> str:
    """One line for every use of the unknown name ``name`` (a deleted parameter, a typo)."""
    listed = ", ".join(uses[:3]) + (f" and {len(uses) - 3} more" if len(uses) > 3 else "")
    return (
        f"{file}: {_render(['parameters', name])}: missing, but used by {listed} (the file's "
        f"parameters: {known})"
    )


# ---------------------------------------------------------------------------- error messages


def _show(value: Any) -> str:
    """A value for a message: bounded and escaped (``models.display.shown``)."""
    return shown(value)


def _render(parts: Sequence[Any]) -> str:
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
        return f"{file}: {_render(parts)}: missing; expected {description or 'a value'}"
    if kind == "extra_forbidden":
        parent, _ = _schema_at(loc[:-1], root)
        allowed = ", ".join(parent.model_fields) if _is_model(parent) else "none"
        return f"{file}: {_render(parts)} = {_show(raw)}: unknown key; expected one of: {allowed}"
    if kind in ("union_tag_invalid", "union_tag_not_found"):
        tags = ", ".join(repr(_tag(m)) for m in get_args(annotation)) if annotation else "?"
        key = _render([*parts, "type"])
        if kind == "union_tag_not_found" or not isinstance(raw, dict) or "type" not in raw:
            return f"{file}: {key}: missing; expected one of {tags}"
        return f"{file}: {key} = {_show(raw['type'])}: expected one of {tags}"
    shown = _show(raw) if found else "(absent)"
    if isinstance(raw, str) and kind in _COMPARISONS:  # what the expression came to
        shown += f" (= {schema.evaluate_number(raw, parameters):.12g})"
    return f"{file}: {_render(parts)} = {shown}: {_expected(kind, error['msg'], ctx, description)}"


def _format_errors(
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
            unknown[cause.name].setdefault(_render(_locate(data, tuple(item["loc"]))[0]), item)
            continue
        line = _format_error(item, data, file, parameters, root)
        if line not in lines:
            lines.append(line)
    known = _known(parameters)
    out = []
    for entry in lines:
        if isinstance(entry, _UnknownName):
            uses = unknown[entry.name]
            if len(uses) == 1:  # its own line says it best: the key, the value, the known names
                entry = _format_error(next(iter(uses.values())), data, file, parameters, root)
            else:
                entry = _unknown_line(file, entry.name, list(uses), known)
        out.append(entry)
    return out


class _UnknownName(str):
    """A place in a list of message lines held for the uses of an unknown parameter."""

    @property
    def name(self) -> str:
        return str(self)


# ---------------------------------------------------------------------------- cross-checks


def _joint_names(spec: schema.TaskFile, hand: urdf.UrdfHand | None) -> dict[str, list[str]]:
    """Per finger name, its joints' names (a URDF hand: its chains' movable joints)."""
    if hand is None:
        return {f.name: [j.name for j in f.joints] for f in spec.hand.fingers}
    return {f.name: [j.name for j in f.chain.joints] for f in hand.fingers}


def _cross_check(spec: schema.TaskFile, file: str, hand: urdf.UrdfHand | None = None) -> list[str]:
    """Checks that relate fields to each other, with their key paths (``hand``: the URDF hand
    read for the task, whose joints the grasp and the velocity limits name)."""
    lines: list[str] = []
    fingers = spec.hand.fingers
    listed = isinstance(spec.hand, schema.HandSpec)
    seen: dict[str, str] = {}
    joint_names: dict[str, str] = {}
    for i, finger in enumerate(fingers):
        key = f"hand.fingers[{i}]"
        if finger.name in seen:
            lines.append(
                f"{file}: {key}.name = {finger.name!r}: expected a unique finger name "
                f"({seen[finger.name]}.name has it)"
            )
        elif finger.name == OBJECT_BODY or _LINK_NAME.search(finger.name):
            lines.append(
                f"{file}: {key}.name = {finger.name!r}: expected a name other than "
                f"{OBJECT_BODY!r} and not ending in _link<j> (collision body names)"
            )
        seen.setdefault(finger.name, key)
        if not listed:
            for s, shape in enumerate(finger.tip_collision or []):
                if shape.attach is not None:
                    lines.append(
                        f"{file}: {key}.tip_collision[{s}].attach = {shape.attach!r}: expected no "
                        "'attach' (tip_collision shapes are on the fingertip)"
                    )
            continue
        for j, joint in enumerate(finger.joints):
            joint_key = f"{key}.joints[{j}]"
            if joint.name in joint_names:
                lines.append(
                    f"{file}: {joint_key}.name = {joint.name!r}: expected a joint name unique in "
                    f"the hand ({joint_names[joint.name]}.name has it)"
                )
            joint_names.setdefault(joint.name, joint_key)
        for s, shape in enumerate(finger.collision):
            if isinstance(shape.attach, int) and shape.attach >= len(finger.joints):
                lines.append(
                    f"{file}: {key}.collision[{s}].attach = {shape.attach}: expected 'tip' or a "
                    f"joint index 0..{len(finger.joints) - 1} of finger {finger.name}"
                )
    for s, shape in enumerate(spec.object.collision):
        if shape.attach is not None:
            lines.append(
                f"{file}: object.collision[{s}].attach = {shape.attach!r}: "
                "expected no 'attach' on an object shape (it moves with the object)"
            )
    for s, shape in enumerate(spec.obstacles):
        if isinstance(shape, schema.SurfaceShape):
            lines.append(
                f"{file}: obstacles[{s}].type = 'surface': expected a shape of its own (a "
                "surface shape is generated from the object's or a fingertip's surface)"
            )
    names = [f.name for f in fingers]
    if len(set(names)) != len(names):
        return lines  # the grasp cannot be matched to the fingers
    joints_of = _joint_names(spec, hand) if listed or hand is not None else {}
    for name, grasp in spec.grasp.fingers.items():
        key = _render(["grasp", "fingers", name])
        if name not in seen:
            lines.append(
                f"{file}: {key}: unknown finger; expected one of the hand's fingers: "
                f"{', '.join(names)}"
            )
            continue
        n = len(joints_of.get(name, ()))
        if grasp.joints is not None and name in joints_of and len(grasp.joints) != n:
            lines.append(
                f"{file}: {key}.joints = {_show(grasp.joints)}: expected {n} values (one per "
                f"joint of {name}: {', '.join(joints_of[name]) or 'none'}), got "
                f"{len(grasp.joints)}"
            )
    for name in names:
        if name not in spec.grasp.fingers:
            lines.append(
                f"{file}: grasp.fingers.{name}: missing; expected the initial contact or joints "
                f"of finger {name}"
            )
    if listed or hand is not None:
        lines += _check_joint_limits(spec, file, joints_of, hand)
    return lines


def _urdf_velocity(hand: urdf.UrdfHand | None) -> dict[str, float | None]:
    """Per joint name, the URDF's velocity limit (None where it gives none)."""
    if hand is None:
        return {}
    return {
        j.name: v
        for f in hand.fingers
        for j, v in zip(f.chain.joints, f.velocity_limits, strict=True)
    }


def _check_joint_limits(
    spec: schema.TaskFile,
    file: str,
    joints_of: Mapping[str, Sequence[str]],
    hand: urdf.UrdfHand | None,
) -> list[str]:
    """Every joint needs a velocity limit: the task's (one number, or by name) or else the
    URDF's ``<limit velocity>``; acceleration limits, when given by name, name every joint."""
    all_joints = [name for names in joints_of.values() for name in names]
    urdf_velocity = _urdf_velocity(hand)
    lines = []
    if isinstance(spec.hand, schema.HandSpec) and spec.joint_velocity_limits is None:
        lines.append(
            f"{file}: joint_velocity_limits: missing; expected one number (rad/s or m/s) or a "
            "mapping joint name -> number"
        )
    for key in ("joint_velocity_limits", "joint_acceleration_limits"):
        limits = getattr(spec, key)
        if limits is not None and schema.ALL_JOINTS in limits:
            continue
        for name in limits or {}:
            if name not in all_joints:
                lines.append(
                    f"{file}: {_render([key, name])}: unknown joint; expected one of: "
                    f"{', '.join(all_joints)}"
                )
        if limits is None and (key == "joint_acceleration_limits" or hand is None):
            continue  # acceleration: the default; velocity of a listed hand: reported above
        for name in all_joints:
            from_urdf = key == "joint_velocity_limits" and urdf_velocity.get(name) is not None
            if name not in (limits or {}) and not from_urdf:
                note = (
                    f" (the URDF gives no <limit velocity> for {name})"
                    if key == "joint_velocity_limits" and hand is not None
                    else ""
                )
                lines.append(
                    f"{file}: {key}.{name}: missing; expected the limit of every joint (or one "
                    f"number for all){note}"
                )
    return lines


# ---------------------------------------------------------------------------- building


def _pose(spec: schema.Pose | schema.FullPose) -> np.ndarray:
    """The 4x4 transformation of a pose."""
    T = np.eye(4)
    T[:3, :3] = se3.quaternion_rotation(spec.quaternion)
    T[:3, 3] = spec.position
    return T


class _Builder:
    """Builds the models objects of a validated task; collects errors with their key paths."""

    def __init__(
        self,
        spec: schema.TaskFile,
        path: Path,
        parameters: dict[str, float],
        hand: urdf.UrdfHand | None = None,
    ) -> None:
        self.spec, self.path, self.file = spec, path, printable(str(path))
        self.parameters = parameters
        self.hand = hand
        self.lines: list[str] = []
        self.inputs: list[Path] = [path]  # every file the task is built from
        if hand is not None:
            self.inputs.append(hand.path)

    def _fail(self, key: str, message: str) -> None:
        self.lines.append(f"{self.file}: {key}: {message}")

    # -- pieces
    def surface(self, spec: Any, key: str, name: str) -> ParametricSurface | None:
        try:
            if isinstance(spec, schema.CylinderSurface):
                return Cylinder(spec.radius, spec.height, name=name)
            if isinstance(spec, schema.SphereSurface):
                return Sphere(spec.radius, name=name)
            if isinstance(spec, schema.EllipsoidSurface):
                return Ellipsoid(spec.a, spec.b, spec.c, name=name)
            if isinstance(spec, schema.TorusSurface):
                return Torus(spec.major_radius, spec.minor_radius, name=name)
            if isinstance(spec, schema.PlaneSurface):
                return Plane(spec.u_range, spec.v_range, name=name)
            return self.parametric(spec, key, name)
        except ValueError as error:
            self._fail(key, f"expected a valid {spec.type} surface: {error}")
            return None

    def parametric(
        self, spec: schema.ParametricSurfaceSpec, key: str, name: str
    ) -> ParametricSurface | None:
        u, v = ca.SX.sym("u"), ca.SX.sym("v")
        texts = (spec.x, spec.y, spec.z)
        ok = True
        for axis, text in zip("xyz", texts, strict=True):
            try:
                evaluate(text, {**self.parameters, "u": u, "v": v})
            except ExpressionError as error:
                self._fail(
                    f"{key}.{axis} = {_show(text)}", f"expected an expression in u, v: {error}"
                )
                ok = False
        if not ok:
            return None
        return ParametricSurface(texts, spec.u_range, spec.v_range, self.parameters, name=name)

    def patch(self, spec: schema.PatchSpec | None, surface: ParametricSurface) -> Patch:
        u = spec.u if spec is not None and spec.u is not None else surface.u_range
        v = spec.v if spec is not None and spec.v is not None else surface.v_range
        return (tuple(u), tuple(v))  # type: ignore[return-value]

    def shape(
        self, spec: Any, key: str, surface: ParametricSurface | None = None
    ) -> geometry.Shape | None:
        """The collision shape of a shape spec; ``surface`` is the body's own surface (for a
        ``surface`` shape)."""
        if isinstance(spec, schema.SurfaceShape):
            if surface is None:
                return None  # the surface failed to build: its error is reported
            try:
                return surface_shape(surface, spec.resolution)
            except ValueError as error:
                self._fail(key, f"expected a surface that can be meshed: {error}")
                return None
        T = _pose(spec.pose)
        try:
            if isinstance(spec, schema.CapsuleShape):
                return geometry.Capsule(spec.radius, spec.length, T_BS=T)
            if isinstance(spec, schema.CylinderShape):
                return geometry.Cylinder(spec.radius, spec.length, spec.model, T_BS=T)
            if isinstance(spec, schema.SphereShape):
                return geometry.Sphere(spec.radius, T_BS=T)
            if isinstance(spec, schema.BoxShape):
                return geometry.Box(spec.extents, T_BS=T)
            mesh = Path(spec.path)
            mesh = mesh if mesh.is_absolute() else self.path.parent / mesh
            if not mesh.exists():
                self._fail(
                    f"{key}.path = {_show(spec.path)}",
                    f"expected a mesh file; there is none at {printable(str(mesh))}",
                )
                return None
            if same_file(mesh, self.path):
                self._fail(f"{key}.path = {_show(spec.path)}", "expected a mesh, not the task file")
                return None
            self.inputs.append(mesh)
            return geometry.Mesh(mesh, T_BS=T)
        except (ValueError, OSError) as error:
            self._fail(key, f"expected a valid {spec.type} shape: {error}")
            return None

    def finger(self, i: int, spec: schema.FingerSpec | schema.UrdfFingerSpec) -> Finger | None:
        key = f"hand.fingers[{i}]"
        tip = self.surface(spec.tip_surface, f"{key}.tip_surface", f"{spec.name}_tip")
        if tip is None:
            return None
        if self.hand is not None:
            return Finger(spec.name, self.hand.fingers[i].chain, tip)
        joints = [
            Joint(
                JointType(j.type),
                np.array(j.axis),
                _pose(j.origin),
                j.limits[0],
                j.limits[1],
                j.name,
            )
            for j in spec.joints
        ]
        chain = Chain(joints, base=_pose(spec.base), end=_pose(spec.tip))
        return Finger(spec.name, chain, tip)

    def bodies(
        self, object_surface: ParametricSurface | None, fingers: Sequence[Finger | None]
    ) -> tuple[tuple[CollisionBody, ...], tuple[tuple[str, str], ...]]:
        """The collision bodies and the pairs left out of the checks: a link and its parent
        (consecutive joint frames; the fingertip's parent is the last joint's frame) and
        bodies fixed to each other; a URDF hand's come from ``problems.urdf``."""
        bodies = []
        shapes = [
            self.shape(s, f"object.collision[{k}]", object_surface)
            for k, s in enumerate(self.spec.object.collision)
        ]
        if shapes:
            bodies.append(CollisionBody(OBJECT_BODY, None, None, tuple(shapes)))
        excluded: list[tuple[str, str]] = []
        if self.hand is not None:  # the palm's bodies, then each finger's: tip, links outwards
            bodies += [b for b in self.hand.bodies if b.finger is None]
            excluded += self.hand.excluded
        for i, finger in enumerate(self.spec.hand.fingers):
            tip = None if fingers[i] is None else fingers[i].tip
            key = f"hand.fingers[{i}]"
            if self.hand is not None:
                given = finger.tip_collision
                if given is None:
                    tip_shapes = list(self.hand.fingers[i].tip_shapes)
                else:
                    tip_shapes = [
                        self.shape(s, f"{key}.tip_collision[{k}]", tip) for k, s in enumerate(given)
                    ]
                if tip_shapes:
                    bodies.append(CollisionBody(finger.name, i, None, tuple(tip_shapes)))
                links = [b for b in self.hand.bodies if b.finger == i]
                bodies += sorted(links, key=lambda b: b.link)
                continue
            groups: dict[int | None, list[geometry.Shape | None]] = {}
            for k, s in enumerate(finger.collision):
                link = s.attach if isinstance(s.attach, int) else None
                groups.setdefault(link, []).append(self.shape(s, f"{key}.collision[{k}]", tip))
            frames = sorted(groups, key=lambda j: -1 if j is None else j)
            for link in frames:
                name = finger.name if link is None else f"{finger.name}_link{link}"
                bodies.append(CollisionBody(name, i, link, tuple(groups[link])))
            last = len(finger.joints) - 1
            for link in frames:
                if link is None:
                    continue
                name = f"{finger.name}_link{link}"
                if link + 1 in groups:
                    excluded.append((name, f"{finger.name}_link{link + 1}"))
                if link == last and None in groups:
                    excluded.append((name, finger.name))
        for k, s in enumerate(self.spec.obstacles):
            shape = self.shape(s, f"obstacles[{k}]")
            bodies.append(CollisionBody(f"obstacle{k}", None, None, (shape,), static=True))
        return tuple(bodies), tuple(excluded)

    # -- the initial grasp
    def grasp(
        self, system: GraspedSystem, patches: Mapping[str, Patch], object_patch: Patch
    ) -> tuple[np.ndarray, np.ndarray]:
        T_PO = _pose(self.spec.grasp.object_pose)
        surface = system.object_surface
        thetas, phis = [], []
        unreachable: dict[str, tuple[float, float]] = {}
        lines: list[str] = []
        for finger in system.fingers:
            given = self.spec.grasp.fingers[finger.name]
            chain = finger.chain
            if given.u_o is not None or given.point is not None:
                result = self.reach_point(finger, given, T_PO, surface, patches[finger.name])
                if not result.reached:
                    unreachable[finger.name] = (result.translation, result.rotation)
                    lines.append(self.unreachable(finger.name, given, result))
                theta, phi = result.theta, result.phi
            elif given.contact is not None:
                phi = np.array(given.contact)
                T_FO = np.asarray(contact_transform(surface, finger.tip, phi))
                guess = np.zeros(finger.n_joints) if given.joints is None else given.joints
                theta, _ = chain.inverse_kinematics(T_PO @ se3.inverse(T_FO), guess)
            else:
                theta = np.array(given.joints)
                T_FO = np.asarray(se3.inverse(chain.forward(theta))) @ T_PO
                guess = contact_guess(surface, object_patch, finger.tip, patches[finger.name], T_FO)
                # the best φ even when the surfaces do not touch: check_closure says how far
                phi, _ = solve_contact_coordinates(surface, finger.tip, T_FO, guess)
            thetas.append(theta)
            phis.append(phi)
        if lines:
            raise InfeasibleTaskError(self.path, unreachable, lines)
        q0 = system.join(thetas, phis)
        self.check_closure(system, q0, T_PO)
        return q0, T_PO

    def reach_point(
        self,
        finger: Finger,
        given: schema.FingerGrasp,
        T_PO: np.ndarray,
        surface: ParametricSurface,
        patch: Patch,
    ) -> Reach:
        """Joints and u_f, ψ for a finger whose grasp gives the object point to touch."""
        if given.point is not None:
            u_o, distance = nearest_point(surface, given.point)
            logger.info(
                "grasp.fingers.%s.point: the nearest surface point is u_o = [%.12g, %.12g], "
                "%.3g m away",
                finger.name,
                *u_o,
                distance,
            )
        else:
            u_o = np.array(given.u_o)
        return reach(finger.chain, surface, finger.tip, T_PO, u_o, patch, given.joints)

    def unreachable(self, name: str, given: schema.FingerGrasp, result: Reach) -> str:
        key = "point" if given.point is not None else "u_o"
        value = given.point if given.point is not None else given.u_o
        u_o = ", ".join(f"{x:.6g}" for x in result.phi[:2])
        theta = ", ".join(f"{x:.4g}" for x in result.theta)
        return (
            f"{self.file}: grasp.fingers.{name}.{key} = {_show(list(value))}: finger {name} "
            f"cannot reach the object point (u_o = [{u_o}]) within its joint limits and "
            f"fingertip patch: its fingertip patch comes no closer than {result.approach:.3g} m "
            f"to the point, and touching it there the chain is off by {result.translation:.3g} m "
            f"and {result.rotation:.3g} rad at best (joints [{theta}]; tolerance "
            f"{CLOSURE_TOL:g}); move the point, the object or the fingertip patch"
        )

    def check_closure(self, system: GraspedSystem, q0: np.ndarray, T_PO: np.ndarray) -> None:
        offsets, lines = {}, []
        for i, finger in enumerate(system.fingers):
            E = se3.inverse(np.asarray(system.extended_transform(q0, i))) @ T_PO
            translation = float(np.linalg.norm(E[:3, 3]))
            rotation = float(np.linalg.norm(np.asarray(se3.log(E))[3:]))
            if max(translation, rotation) > CLOSURE_TOL:
                offsets[finger.name] = (translation, rotation)
                given = self.spec.grasp.fingers[finger.name]
                how = "contact" if given.contact is not None else "joints"
                if given.u_o is not None or given.point is not None:
                    how = "object point"
                lines.append(
                    f"{self.file}: grasp.fingers.{finger.name}: the initial grasp does not close: "
                    f"finger {finger.name} is off by {translation:.3g} m and {rotation:.3g} rad "
                    f"(the object pose through the finger, from its {how}, against "
                    f"grasp.object_pose; tolerance {CLOSURE_TOL:g})"
                )
        residual = float(np.abs(np.asarray(system.closure_residual(q0))).max(initial=0.0))
        if residual > CLOSURE_TOL:
            lines.append(
                f"{self.file}: grasp: closure residual {residual:.3g} (eq. 35, m and rad) above "
                f"{CLOSURE_TOL:g}"
            )
        if lines:
            raise InfeasibleTaskError(self.path, offsets, lines)

    # -- the goal
    def goal(self) -> Goal:
        spec = self.spec.goal
        if spec.rotate is not None:
            r = spec.rotate
            centre = None if r.centre is None else np.array(r.centre)
            return RotateGoal(np.array(r.axis), r.angle, r.rate, centre)
        if spec.orient is not None:
            o = spec.orient
            if o.quaternion is not None:
                R = np.asarray(se3.quaternion_rotation(o.quaternion))
            else:
                R = np.asarray(se3.rotation_about(o.axis, o.angle))
            return OrientGoal(R, o.rate)
        if spec.pose is not None:
            p = spec.pose
            return PoseGoal(_pose(p), p.linear_rate, p.angular_rate)
        w = spec.waypoints
        return WaypointsGoal(tuple(_pose(k) for k in w.poses), w.linear_rate, w.angular_rate)

    def check_goal(self, problem: Problem) -> None:
        """The goal's path from the start pose must exist (rates for the motions it makes, a
        motion at all); the message names the goal's key."""
        kind = self.spec.goal.kind
        try:
            path = problem.goal.path(problem.T_PO0, problem.length_scale)
        except ValueError as error:
            raise TaskFileError(self.path, [f"{self.file}: goal.{kind}: {error}"]) from None
        if path.length <= GOAL_TOL:
            raise TaskFileError(
                self.path,
                [
                    f"{self.file}: goal.{kind}: the goal is {path.length:.3g} from the start "
                    f"(rad, or m over the length scale), within the goal tolerance {GOAL_TOL:g}: "
                    "there is nothing to do"
                ],
            )
        duration = sum(piece.length / piece.speed for piece in path.pieces)
        if not duration <= MAX_MAGNITUDE:
            raise TaskFileError(
                self.path,
                [
                    f"{self.file}: goal.{kind}: the goal takes {duration:.3g} s at its rates; "
                    f"expected at most {MAX_MAGNITUDE:g} s (faster rates)"
                ],
            )

    # -- all of it
    def build(self) -> Problem:
        spec = self.spec
        object_surface = self.surface(spec.object.surface, "object.surface", "object")
        fingers = [self.finger(i, f) for i, f in enumerate(spec.hand.fingers)]
        bodies, excluded = self.bodies(object_surface, fingers)
        if self.lines or object_surface is None:
            raise TaskFileError(self.path, self.lines)
        grasp = spec.grasp
        moving, holding = [], []
        for finger in fingers:
            given = grasp.fingers[finger.name]
            kind = given.contact_type or grasp.contact_type
            moving.append(kind)
            holding.append(given.holding_contact_type or grasp.holding_contact_type or kind)
        system = GraspedSystem(fingers, object_surface, moving)
        patches = {
            f.name: self.patch(s.tip_patch, f.tip)
            for f, s in zip(fingers, spec.hand.fingers, strict=True)
        }
        object_patch = self.patch(spec.object.patch, object_surface)
        q0, T_PO = self.grasp(system, patches, object_patch)
        q0.setflags(write=False)
        T_PO.setflags(write=False)
        limits = spec.joint_velocity_limits or {}
        urdf_velocity = _urdf_velocity(self.hand)
        joint_names = [j.name for f in fingers for j in f.chain.joints]
        velocity = np.array(
            [
                limits.get(schema.ALL_JOINTS, limits.get(name, urdf_velocity.get(name)))
                for name in joint_names
            ],
            dtype=float,
        )
        velocity.setflags(write=False)
        given = spec.joint_acceleration_limits
        if given is None:
            acceleration = velocity / DEFAULT_ACCELERATION_TIME
        else:
            acceleration = np.array(
                [given.get(schema.ALL_JOINTS, given.get(name)) for name in joint_names],
                dtype=float,
            )
        acceleration.setflags(write=False)
        settings = PlannerSettings(**spec.planner.model_dump())
        goal = self.goal()
        problem = Problem(
            name=spec.name or self.path.stem,
            path=self.path,
            parameters=MappingProxyType(dict(self.parameters)),
            system=system,
            holding_contact_types=tuple(holding),
            q0=q0,
            T_PO0=T_PO,
            fingertip_patches=MappingProxyType(patches),
            object_patch=object_patch,
            mu=spec.friction.mu,
            torsional_mu=spec.friction.torsional_mu,
            characteristic_length=spec.friction.characteristic_length,
            goal=goal,
            joint_velocity_limits=velocity,
            joint_acceleration_limits=acceleration,
            settings=settings,
            bodies=bodies,
            excluded_pairs=excluded,
            input_files=tuple(dict.fromkeys(self.inputs)),
            clearance=spec.clearance,
        )
        self.check_goal(problem)
        return problem
