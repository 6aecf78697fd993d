"""A results table (``planner.app.batch``) summarised: grouped by parameters, as text and figures.

Rows are grouped by one or more keys: a parameter of the sweep (the ``params`` column's
names), ``task``, ``seed`` or ``settings``. By default the keys are the *swept* parameters,
those whose value differs between rows (a parameter set to one value is not swept). A group
reports its runs, how many planned, the success rate, the planning time of its planned runs
(median, min, max; s), their median number of jumps and their smallest margin. Values sort as
numbers where every value of a key is a constant expression (``0.012``, ``2*0.006``), else as
text.
"""

from __future__ import annotations

import io
import json
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hyperjump.models.expression import ExpressionError, evaluate
from hyperjump.planner.app.batch import BatchError
from hyperjump.planner.app.outputs import atomic_write

#: Keys that are columns rather than parameters.
_COLUMN_KEYS = ("task", "seed", "settings")
#: Failed runs listed under a summary (the rest are counted).
_MAX_FAILURES_SHOWN = 10
_MAX_REASON = 100
#: Up to this many values, each has its own tick on a figure's axis.
_MAX_TICKS = 8


def _params(row: Mapping[str, Any]) -> dict[str, str]:
    text = row.get("params")
    return json.loads(text) if text else {}


def parameter_names(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Every parameter name of the rows, in first-seen order."""
    names: dict[str, None] = {}
    for row in rows:
        names.update(dict.fromkeys(_params(row)))
    return list(names)


def swept_parameters(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The parameters whose value differs between rows (absent counts as a value)."""
    return [
        name for name in parameter_names(rows) if len({_params(row).get(name) for row in rows}) > 1
    ]


def key_value(row: Mapping[str, Any], key: str) -> str | None:
    """A row's value of a grouping key (a parameter or one of ``task``, ``seed``,
    ``settings``), as text."""
    if key in _COLUMN_KEYS:
        value = row.get(key)
        return None if value is None else str(value)
    return _params(row).get(key)


def _number(text: str | None) -> float | None:
    if text is None:
        return None
    try:
        value = evaluate(text, {})
    except ExpressionError:
        return None
    return value if isinstance(value, float) else None


def _sort_key(values: Sequence[str | None]) -> Any:
    """Sorting for the values of one key: numeric when every value is a constant number."""
    numbers = [_number(v) for v in values]
    if all(n is not None for n in numbers):
        return lambda v: (0, _number(v), "")
    return lambda v: (1, 0.0, "" if v is None else v)


def check_keys(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> None:
    """``BatchError`` naming a key that is neither a parameter nor a grouping column."""
    known = [*parameter_names(rows), *_COLUMN_KEYS]
    for key in keys:
        if key not in known:
            raise BatchError(
                f"--by {key}: not a key of the table; expected one of {', '.join(known)}"
            )


def default_keys(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The swept parameters, or ``task`` when none is swept."""
    return swept_parameters(rows) or ["task"]


@dataclass
class Group:
    """The rows with one value of each grouping key.

    Attributes
    ----------
    values
        The keys' values (text; None where a row has no such parameter).
    rows
        The rows, in table order.
    """

    values: tuple[str | None, ...]
    rows: list[Mapping[str, Any]] = field(default_factory=list)

    @property
    def planned(self) -> list[Mapping[str, Any]]:
        """The rows that planned."""
        return [r for r in self.rows if r.get("outcome") == "planned"]

    @property
    def success_rate(self) -> float:
        """Planned runs / runs."""
        return len(self.planned) / len(self.rows) if self.rows else 0.0

    @property
    def planning_times(self) -> list[float]:
        """Planning time of each planned run (s)."""
        times = (r.get("planning_time_s") for r in self.planned)
        return [float(t) for t in times if t is not None]


def group(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> list[Group]:
    """The rows grouped by ``keys`` (sorted by the first key, then the next, ...)."""
    groups: dict[tuple[str | None, ...], Group] = {}
    for row in rows:
        values = tuple(key_value(row, key) for key in keys)
        groups.setdefault(values, Group(values)).rows.append(row)
    order = list(groups)
    for k in reversed(range(len(keys))):
        sort = _sort_key([v[k] for v in order])
        order.sort(key=lambda values, k=k, sort=sort: sort(values[k]))
    return [groups[values] for values in order]


def _time_text(times: Sequence[float]) -> str:
    if not times:
        return "-"
    return f"{statistics.median(times):.2f} ({min(times):.2f}..{max(times):.2f})"


def format_summary(rows: Sequence[Mapping[str, Any]], keys: Sequence[str], source: str) -> str:
    """The summary as text: a headline, one line per group, then the failed runs."""
    planned = sum(r.get("outcome") == "planned" for r in rows)
    failed = len(rows) - planned
    counts: dict[str, int] = {}
    for row in rows:
        if row.get("outcome") != "planned":
            counts[str(row.get("outcome"))] = counts.get(str(row.get("outcome")), 0) + 1
    how = f" ({', '.join(f'{k} {n}' for k, n in sorted(counts.items()))})" if counts else ""
    lines = [f"{source}: {len(rows)} runs: {planned} planned, {failed} failed{how}"]
    header = [*keys, "runs", "planned", "success", "planning time s: median (min..max)", "jumps"]
    header.append("smallest margin")
    table = [header]
    for g in group(rows, keys):
        jumps = [int(r["jumps"]) for r in g.planned if r.get("jumps") is not None]
        margins = [float(r["min_margin"]) for r in g.planned if r.get("min_margin") is not None]
        table.append(
            [
                *("-" if v is None else v for v in g.values),
                str(len(g.rows)),
                str(len(g.planned)),
                f"{100 * g.success_rate:.0f} %",
                _time_text(g.planning_times),
                f"{statistics.median(jumps):g}" if jumps else "-",
                f"{min(margins):.3g}" if margins else "-",
            ]
        )
    widths = [max(len(line[c]) for line in table) for c in range(len(header))]
    for line in table:
        cells = (cell.ljust(w) for cell, w in zip(line, widths, strict=True))
        lines.append(("  " + "  ".join(cells)).rstrip())
    failures = [r for r in rows if r.get("outcome") != "planned"]
    if failures:
        lines.append("failed runs:")
        for row in failures[:_MAX_FAILURES_SHOWN]:
            reason = str(row.get("reason") or "")
            if len(reason) > _MAX_REASON:
                reason = reason[: _MAX_REASON - 3] + "..."
            lines.append(
                f"  {row.get('run')} {row.get('params')} seed {row.get('seed')}: "
                f"{row.get('outcome')}: {reason}"
            )
        if len(failures) > _MAX_FAILURES_SHOWN:
            lines.append(f"  ... and {len(failures) - _MAX_FAILURES_SHOWN} more")
    return "\n".join(lines)


def render_png(rows: Sequence[Mapping[str, Any]], keys: Sequence[str], dpi: int = 110) -> bytes:
    """Success rate and planning time against each key, one column per key, as PNG bytes.

    Top: the share of runs that planned at each value (over every other key). Bottom: the
    planning time (s) of each planned run (points) and their median (line). A key whose values
    are all numbers has a numeric axis, otherwise one position per value; each value has a
    tick labelled as the sweep writes it (up to eight values).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    if not rows:
        raise BatchError("the results table has no rows to plot")
    figure = Figure(figsize=(4.2 * len(keys) + 0.6, 6.0), layout="constrained")
    axes = figure.subplots(2, len(keys), squeeze=False, sharex="col")
    for column, key in enumerate(keys):
        groups = group(rows, [key])
        labels = ["-" if g.values[0] is None else str(g.values[0]) for g in groups]
        numbers = [_number(g.values[0]) for g in groups]
        numeric = all(n is not None for n in numbers)
        x = [float(n) for n in numbers] if numeric else list(range(len(groups)))  # type: ignore[arg-type]
        top, bottom = axes[0][column], axes[1][column]
        top.plot(x, [g.success_rate for g in groups], "o-", color="tab:blue")
        top.set_ylim(-0.05, 1.05)
        top.set_ylabel("success rate")
        top.set_title(f"{len(rows)} runs against {key}")
        top.grid(alpha=0.3)
        medians_x, medians = [], []
        for position, g in zip(x, groups, strict=True):
            times = g.planning_times
            bottom.plot([position] * len(times), times, ".", color="tab:orange", alpha=0.6)
            if times:
                medians_x.append(position)
                medians.append(statistics.median(times))
        bottom.plot(medians_x, medians, "-", color="tab:red", label="median")
        bottom.set_ylim(bottom=0)
        bottom.set_ylabel("planning time (s)")
        bottom.set_xlabel(key)
        bottom.grid(alpha=0.3)
        if medians:
            bottom.legend(loc="best", fontsize="small")
        if not numeric or len(x) <= _MAX_TICKS:  # a tick at each value, as the sweep gives it
            bottom.set_xticks(x, labels, rotation=30 if len(labels) > 4 else 0)
        else:
            bottom.locator_params(axis="x", nbins=_MAX_TICKS)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def plot_summary(rows: Sequence[Mapping[str, Any]], keys: Sequence[str], path: str | Path) -> None:
    """Write ``render_png(rows, keys)`` to ``path`` atomically."""
    data = render_png(rows, keys)
    atomic_write(path, data)
