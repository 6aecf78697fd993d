"""The baton for other parameters (issue 12's ranges): object radii 5-30 mm, fingertip radii
0.2-1.0 times the object's, lengths 3-20 radii, rates 0.2-6 rad/s.

A property, drawn by hypothesis (derandomised, a fixed number of examples, so the suite is
deterministic): one and two half turns are planned, every limit verified by the planner,
the goal reached, the first half turn with the paper's hyperspace jumps in the paper's order
(f3, f1, f2). The paper's grasp (a) needs a baton longer than π r_f (its contacts sit at
u = ±π r_f/2 along the axis), so lengths below 1.1 π r_f are left out. Where the paper's
contact coordinates (eqs. 53-86) come out is pinned for two parameter sets in
tests/test_search.py; for some sets with a large fingertip the search re-engages
finger 1 at d elsewhere on its patch (valid, not eq. 79's point).
"""

from __future__ import annotations

import math

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hyperjump import problems
from hyperjump.planner.plan import PlanStatus
from hyperjump.planner.registry import plan
from hyperjump.planner.verify import violations
from tests.paths import BATON

EXAMPLES = 4


@settings(derandomize=True, database=None, deadline=None, max_examples=EXAMPLES)
@given(
    r_o=st.floats(0.005, 0.03),
    fingertip=st.floats(0.2, 1.0),
    length=st.floats(3.0, 20.0),
    omega=st.floats(0.2, 6.0),
)
def test_one_and_two_half_turns_take_the_papers_jumps(r_o, fingertip, length, omega):
    # (a) puts contacts at u = ±π r_f / 2 along the baton: a baton shorter than π r_f (with
    # room for the fingertip) cannot be held so; the ranges include such corners
    assume(length >= 1.1 * math.pi * fingertip)
    values = {"r_o": r_o, "r_f": fingertip * r_o, "h": length * r_o, "omega": omega}
    for half_turns in (1, 2):
        overrides = {name: repr(value) for name, value in values.items()}
        problem = problems.load(BATON, overrides={**overrides, "half_turns": str(half_turns)})
        result = plan(problem, smooth=False)
        assert result.status is PlanStatus.PLANNED, (values, half_turns, result.reason)
        assert violations(problem, result) == []
        released = [s.released for s in result.segments if s.released]
        assert released[:3] == ["f3", "f1", "f2"], (values, released)
        assert result.object_angle == math.copysign(half_turns * math.pi, result.object_angle)
