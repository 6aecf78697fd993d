"""Shared fixtures: the baton task and the planner's plan of its half turn (built once), and a
mocked search clock for the time limit."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import pytest

from hyperjump import problems
from tests.paths import BATON


@pytest.fixture(scope="session")
def baton_problem():
    return problems.load(BATON)


@pytest.fixture(scope="session")
def baton_plan(baton_problem):
    """``planner.plan`` on the baton: a->b, jump f3, c->d, jump f1, e->f, jump f2."""
    from hyperjump.planner.registry import plan

    return plan(baton_problem)


@dataclasses.dataclass
class SegmentClock:
    """A search clock that counts work, not seconds: it reads ``now`` (s), which only the
    gaiting search's velocity segments advance, by ``step`` (s) each, and the re-engagement
    searches (``planner.search.jumps.reengagement.reengage``), by ``reengagement_step`` (s)
    each as it starts.
    ``reengagements`` counts the re-engagement searches the plan started."""

    step: float
    reengagement_step: float = 0.0
    now: float = 0.0
    reengagements: int = 0


@pytest.fixture
def segment_clock(monkeypatch) -> Callable[..., SegmentClock]:
    """Install a ``SegmentClock`` of the given steps (s per velocity segment, s per
    re-engagement search) as the search clock (``planner.stopwatch.search_clock``, as the
    gaiting search and the jumps read it), so that a test of the time limit does not depend
    on how fast the machine plans."""
    from hyperjump.planner.search import gaiting
    from hyperjump.planner.search.jumps import reengagement, transit

    def install(step: float, reengagement_step: float = 0.0) -> SegmentClock:
        clock = SegmentClock(step, reengagement_step)
        velocity_segment, reengage = gaiting._Search.velocity_segment, gaiting.reengage

        def timed_segment(self, *args, **kwargs):
            segment = velocity_segment(self, *args, **kwargs)
            clock.now += clock.step
            return segment

        def counted_reengage(*args, **kwargs):
            clock.reengagements += 1
            clock.now += clock.reengagement_step
            return reengage(*args, **kwargs)

        monkeypatch.setattr(gaiting, "search_clock", lambda: clock.now)
        monkeypatch.setattr(reengagement, "search_clock", lambda: clock.now)
        monkeypatch.setattr(transit, "search_clock", lambda: clock.now)
        monkeypatch.setattr(gaiting._Search, "velocity_segment", timed_segment)
        monkeypatch.setattr(gaiting, "reengage", counted_reengage)
        return clock

    return install
