"""Where a plan's time goes: wall time per stage, for the summary and the benchmarks.

A planner opens a ``Stopwatch`` for one plan (``with Stopwatch() as clock``); the stages mark
themselves with ``measure("sampling")`` wherever they are, and the time spent inside adds to
that stage's total (nested stages count in both, the outer and the inner). Outside an open
stopwatch ``measure`` costs nothing. The totals are reports, never budgets: no decision of the
planner depends on them.

Stages of the gaiting search: ``velocity`` (velocity segments), ``release`` (holding checks),
``sampling`` (re-engagement draws), ``lookahead`` (verifying candidates), ``refinement``
(IPOPT), ``transit`` (OMPL), ``diagnostics`` (per-sample margins of the segments),
``object_path`` (OMPL in SE(3)), ``validity`` (every limit of a re-engagement candidate),
``seeds`` (the deterministic re-engagement candidates), ``compile`` (building kernels, from
the kernel cache's misses; not part of the time limit), ``verify`` (the final check of the
plan, ``planner.registry``).
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

from hyperjump.models.compiled import build_seconds

F = TypeVar("F", bound=Callable[..., Any])

_active: contextvars.ContextVar[Stopwatch | None] = contextvars.ContextVar(
    "hyperjump_stopwatch", default=None
)


class Stopwatch:
    """Totals of wall time (s) per stage while it is open."""

    def __init__(self) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self._token: contextvars.Token | None = None

    def __enter__(self) -> Stopwatch:
        self._token = _active.set(self)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._token is not None:
            _active.reset(self._token)
            self._token = None

    def report(self) -> dict[str, float]:
        """The totals (s), by stage name, in a fixed order (sorted)."""
        return {name: float(self.totals[name]) for name in sorted(self.totals)}


@contextlib.contextmanager
def measure(stage: str) -> Iterator[None]:
    """Add the time spent inside to ``stage`` of the open stopwatch, if one is open."""
    clock = _active.get()
    if clock is None:
        yield
        return
    started = time.perf_counter()
    try:
        yield
    finally:
        clock.totals[stage] += time.perf_counter() - started


def measured(stage: str) -> Callable[[F], F]:
    """Decorate a function so that its calls count to ``stage`` (``measure``)."""

    def decorate(function: F) -> F:
        @functools.wraps(function)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            with measure(stage):
                return function(*args, **kwargs)

        return wrapper  # type: ignore[return-value]

    return decorate


def search_clock() -> float:
    """The clock of a plan's time limit (s): wall time less the time this process has spent
    building kernels (``models.compiled.build_seconds``). A cold kernel cache (a new
    installation, a new object size) costs seconds of compiling that must not use up the
    plan's time limit: the limit is a safety net for the search, not a build budget."""
    return time.perf_counter() - build_seconds()
