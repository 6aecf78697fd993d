"""Sweep files: many plans described at once (task files x parameter values x seeds x planner
settings), for ``hyperjump batch``.

A sweep file is strict YAML (an unknown key, a wrong type or a missing key is an error naming
its key path, like a task file)::

    description: the baton over two object radii     # optional
    tasks: [../baton.yaml]       # task files, relative to this file (at least one)
    grid:                        # every combination of these values (a product)
      r_o: ["0.010", 0.012]      # a list of values, or one value
    zip:                         # these lists element by element (all of one length),
      r_f: [0.008, 0.009]        #   crossed with the grid
      h: ["0.1", "10*r_f"]
    seeds: [0, 1]                # or {count: 20, start: 0}; default: each task's own seed
    settings:                    # planner settings, one entry per configuration: planner
      - {time_limit: 10}         #   (a name), time_limit (s), smooth (bool); default the task's
      - {time_limit: 10, smooth: false, planner: gaiting}
    timeout: 600                 # wall-clock limit of one run (s), then it is killed

Parameter values are what ``hyperjump plan --set NAME=VALUE`` takes: an expression string over
the task's parameters (evaluated by the task loader, never ``eval``'d) or a number (written as
``repr`` gives it, ``0.012``). Each name must be a parameter of every task of the sweep.

The runs, in this order (the last fastest): tasks, settings, the grid (its keys in file order),
the zip, seeds. A run's identity (``Run.digest``) is a hash of the task file's bytes, its
parameters, its seed and its settings: what a resumed batch compares.

``load_sweep(path)`` raises ``SweepFileError`` (a ``TaskFileError``: exit code 1 in the CLI),
one line per problem: the file, the key path, the value and what was expected.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainValidator,
    StrictBool,
    ValidationError,
)

from hyperjump.models.expression import ExpressionError, evaluate
from hyperjump.problems import schema
from hyperjump.problems.errors import TaskFileError
from hyperjump.problems.messages import format_errors, show
from hyperjump.problems.yaml_read import read_yaml

#: Default wall-clock limit of one run (s): a run still going then is killed and is a row.
DEFAULT_TIMEOUT_S = 600.0


class SweepFileError(TaskFileError):
    """A sweep file that cannot be read or does not follow the sweep schema (see the module
    docstring); ``lines`` has one problem per line."""


# ---------------------------------------------------------------------------- values


def parameter_value(value: Any) -> str:
    """A sweep value as the ``--set`` expression string it stands for.

    Numbers become their ``repr`` (``0.012`` -> ``'0.012'``); a string is stripped and its
    syntax checked (names are checked later, against the task's parameters).

    Raises
    ------
    ValueError
        A boolean, a non-finite number, an empty string, text that is no expression, or any
        other type.
    """
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise ValueError("expected a number or an expression string (what --set takes)")
    if isinstance(value, str):
        text = value.strip()
        if not text:
            raise ValueError("expected a number or an expression string, got an empty string")
    elif not math.isfinite(value):
        raise ValueError("expected a finite number")
    else:
        text = repr(value)
    try:  # the syntax now; the names belong to the task and are checked against it
        evaluate(text, {})
    except ExpressionError as error:
        if "unknown name" not in str(error):
            raise ValueError(f"expected a number or an expression string: {error}") from None
    return text


def _one_or_many(value: Any) -> Any:
    """A grid entry: one value stands for a list of one (checked here, with its key path)."""
    if isinstance(value, list):
        return value
    return [parameter_value(value)]


def _seeds(value: Any) -> Any:
    """``{count: N, start: S}`` -> [S, ..., S + N - 1]; a list passes on to the item checks."""
    if not isinstance(value, dict):
        return value
    unknown = sorted(set(value) - {"count", "start"})
    if unknown or "count" not in value:
        raise ValueError(
            "expected a list of integers >= 0 or a mapping {count: N, start: S} "
            f"(keys count, start), got keys {sorted(value)}"
        )
    count, start = value["count"], value.get("start", 0)
    for name, number, low in (("count", count, 1), ("start", start, 0)):
        if isinstance(number, bool) or not isinstance(number, int) or number < low:
            raise ValueError(f"expected {name} to be an integer >= {low}, got {number!r}")
    return list(range(start, start + count))


Value = Annotated[str, PlainValidator(parameter_value)]
Seed = Annotated[int, Field(strict=True, ge=0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _planner_name(value: Any) -> str:
    if not isinstance(value, str) or not schema.NAME_PATTERN.match(value):
        raise ValueError(f"expected a planner's name: {schema.NAME_RULE}")
    return value


class SettingsSpec(_Strict):
    """One planner configuration: what ``hyperjump plan`` takes besides the task and seed
    (``--planner``, ``--time-limit``, ``--smooth`` / ``--no-smooth``)."""

    planner: Annotated[str, PlainValidator(_planner_name)] | None = Field(
        None, description="the planner by name (plan --planner; default: the task's)"
    )
    time_limit: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)] | None = Field(
        None, description="the planning time limit (s), > 0 (default: the task's)"
    )
    smooth: StrictBool | None = Field(
        None,
        description="true or false: smooth every velocity segment or not (plan --smooth, "
        "--no-smooth); default: the task's planner.smooth",
    )


class SweepFile(_Strict):
    """A whole sweep file (see the module docstring)."""

    description: str | None = None
    tasks: list[str] = Field(min_length=1, description="task files, relative to the sweep file")
    grid: dict[str, Annotated[list[Value], BeforeValidator(_one_or_many)]] = Field(
        default_factory=dict, description="parameter -> list of values (a product)"
    )
    zip: dict[str, Annotated[list[Value], Field(min_length=1)]] = Field(
        default_factory=dict,
        description="parameter -> list of values, all of one length",
    )
    seeds: Annotated[list[Seed], BeforeValidator(_seeds), Field(min_length=1)] | None = Field(
        None, description="seeds: integers >= 0, or {count: N, start: S}"
    )
    settings: list[SettingsSpec] = Field(
        default_factory=lambda: [SettingsSpec()],
        min_length=1,
        description="planner settings (planner, time_limit, smooth), a mapping each",
    )
    timeout: Annotated[float, Field(strict=True, gt=0, allow_inf_nan=False)] = Field(
        DEFAULT_TIMEOUT_S, description="the wall-clock limit of one run (s), > 0"
    )


# ---------------------------------------------------------------------------- runs


@dataclass(frozen=True)
class Run:
    """One plan of a sweep.

    Attributes
    ----------
    task
        The task file's path as the sweep file gives it.
    task_path
        The task file, resolved (absolute).
    task_sha256
        The hex SHA-256 of the task file's bytes when the sweep was read.
    params
        The overrides, name -> ``--set`` expression string, in sweep order.
    seed
        The planner seed, or None for the task's own.
    settings
        The planner settings that differ from the defaults (``planner``, ``time_limit`` s,
        ``smooth``).
    """

    task: str
    task_path: Path
    task_sha256: str
    params: Mapping[str, str]
    seed: int | None
    settings: Mapping[str, Any] = field(default_factory=dict)

    @property
    def digest(self) -> str:
        """The run's identity: hex SHA-256 of (task bytes, parameters, seed, settings)."""
        identity = {
            "task_sha256": self.task_sha256,
            "params": dict(sorted(self.params.items())),
            "seed": self.seed,
            "settings": dict(sorted(self.settings.items())),
        }
        return hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()

    @property
    def name(self) -> str:
        """A short, readable, unique name: the task file's stem and 12 digits of the digest."""
        return f"{self.task_path.stem}-{self.digest[:12]}"


@dataclass(frozen=True)
class Sweep:
    """A read sweep file: its runs (in order), the swept parameter names, the settings
    entries (``settings[k]``, the values that differ from the defaults) and the timeout."""

    path: Path
    description: str | None
    runs: tuple[Run, ...]
    parameters: tuple[str, ...]
    timeout_s: float
    settings: tuple[Mapping[str, Any], ...] = ()


def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file and list its runs.

    Raises
    ------
    SweepFileError
        The file cannot be read, is not YAML, does not follow the schema, names a task file
        that is missing or unreadable, or a parameter that a task does not have; zip lists of
        different lengths; a value, seed, settings entry or task given twice.
    """
    path = Path(path)
    file = str(path)
    try:
        data = read_yaml(path, "sweep file")
    except TaskFileError as error:
        raise SweepFileError(path, error.lines) from None
    try:
        spec = SweepFile.model_validate(data)
    except ValidationError as error:
        raise SweepFileError(path, format_errors(error, data, file, {}, SweepFile)) from None
    lines: list[str] = []
    tasks = _tasks(spec, path, lines)
    _check_parameters(spec, tasks, file, lines)
    _check_repeats(spec, file, lines)
    if lines:
        raise SweepFileError(path, lines)
    runs = _expand(spec, tasks)
    return Sweep(
        path=path,
        description=spec.description,
        runs=tuple(runs),
        parameters=(*spec.grid, *spec.zip),
        timeout_s=spec.timeout,
        settings=tuple(s.model_dump(exclude_defaults=True) for s in spec.settings),
    )


def _tasks(spec: SweepFile, path: Path, lines: list[str]) -> list[tuple[Path, str, list[str]]]:
    """Per task: (resolved path, SHA-256 of its bytes, its parameter names)."""
    out = []
    seen: dict[Path, int] = {}
    for i, given in enumerate(spec.tasks):
        key = f"{path}: tasks[{i}] = {show(given)}"
        task = Path(given)
        task = (task if task.is_absolute() else path.parent / task).resolve()
        if task in seen:
            lines.append(f"{key}: expected each task once (tasks[{seen[task]}] is {task})")
            continue
        seen[task] = i
        if not task.is_file():
            lines.append(f"{key}: expected a task file; there is none at {task}")
            continue
        try:
            raw = task.read_bytes()
            data = read_yaml(task)
        except (OSError, TaskFileError) as error:
            reason = "; ".join(error.lines) if isinstance(error, TaskFileError) else str(error)
            lines.append(f"{key}: expected a readable task file: {reason}")
            continue
        parameters = data.get("parameters") or {}
        names = [str(k) for k in parameters] if isinstance(parameters, dict) else []
        out.append((task, hashlib.sha256(raw).hexdigest(), names))
    return out


def _check_parameters(
    spec: SweepFile, tasks: Sequence[tuple[Path, str, list[str]]], file: str, lines: list[str]
) -> None:
    for section in ("grid", "zip"):
        for name in getattr(spec, section):
            key = f"{file}: {section}.{name}"
            if not schema.NAME_PATTERN.match(name):
                lines.append(f"{key}: {schema.NAME_RULE}")
                continue
            if section == "zip" and name in spec.grid:
                lines.append(f"{key}: expected a parameter in grid or zip, not both")
                continue
            for task, _, names in tasks:
                if name not in names:
                    known = ", ".join(names) or "none"
                    lines.append(
                        f"{key}: unknown parameter of {task}; expected one of its parameters: "
                        f"{known}"
                    )
    lengths = {name: len(values) for name, values in spec.zip.items()}
    if len(set(lengths.values())) > 1:
        shown = ", ".join(f"{name} {n}" for name, n in lengths.items())
        lines.append(f"{file}: zip: expected lists of one length, got {shown}")


def _first_repeat(items: Sequence[Any]) -> tuple[int, int] | None:
    seen: dict[Any, int] = {}
    for k, item in enumerate(items):
        if item in seen:
            return seen[item], k
        seen[item] = k
    return None


def _check_repeats(spec: SweepFile, file: str, lines: list[str]) -> None:
    """A value given twice would make two identical runs: an error, with both places."""
    for section in ("grid", "zip"):
        for name, values in getattr(spec, section).items():
            repeat = _first_repeat(values)
            if repeat is not None and section == "grid":
                first, again = repeat
                lines.append(
                    f"{file}: {section}.{name}[{again}] = {values[again]!r}: expected each value "
                    f"once ({section}.{name}[{first}] has it)"
                )
    if spec.zip:
        rows = list(zip(*spec.zip.values(), strict=False))
        repeat = _first_repeat(rows)
        if repeat is not None:
            first, again = repeat
            lines.append(
                f"{file}: zip: entry [{again}] = {rows[again]!r}: expected each combination once "
                f"(entry [{first}] has it)"
            )
    if spec.seeds is not None:
        repeat = _first_repeat(spec.seeds)
        if repeat is not None:
            first, again = repeat
            lines.append(
                f"{file}: seeds[{again}] = {spec.seeds[again]!r}: expected each seed once "
                f"(seeds[{first}] has it)"
            )
    settings = [s.model_dump_json(exclude_defaults=True) for s in spec.settings]
    repeat = _first_repeat(settings)
    if repeat is not None:
        first, again = repeat
        lines.append(
            f"{file}: settings[{again}] = {settings[again]}: expected each configuration once "
            f"(settings[{first}] has it)"
        )


def _expand(spec: SweepFile, tasks: Sequence[tuple[Path, str, list[str]]]) -> list[Run]:
    grid_names = list(spec.grid)
    grid = list(itertools.product(*spec.grid.values()))
    zip_names = list(spec.zip)
    zipped = list(zip(*spec.zip.values(), strict=True)) if spec.zip else [()]
    seeds: list[int | None] = list(spec.seeds) if spec.seeds is not None else [None]
    runs = []
    for (task_path, sha, _), given in zip(tasks, spec.tasks, strict=True):
        for settings in spec.settings:
            chosen = settings.model_dump(exclude_defaults=True)
            for combination in grid:
                for row in zipped:
                    params = dict(zip(grid_names, combination, strict=True))
                    params.update(zip(zip_names, row, strict=True))
                    for seed in seeds:
                        runs.append(Run(given, task_path, sha, params, seed, chosen))
    return runs
