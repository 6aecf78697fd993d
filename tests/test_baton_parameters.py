"""The baton for other parameters (issue 12's ranges), as a property: object radii 5-30 mm,
fingertip radii 0.2-1.0 times the object's, lengths 3-20 object radii and rates 0.2-6 rad/s.

One and two half turns are planned with the paper's gait (a→b, f3, c→d, f1, e→f, f2, a', and
again for the second half turn), every configuration between segments has the paper's contact
coordinates (eqs. 53-86, correction 11), every limit holds in the written plan, and the goal is
reached.

The one part of the ranges left out is the paper's own condition r_f < h/π (§3.5: "this bound
on the size of the fingertips is required to provide sufficient room to move"): with the
contacts at u = ±π r_f/2 at configuration (a), a shorter baton has no room for them. Hypothesis
runs derandomised with a fixed number of examples, so the suite stays deterministic; the
explicit examples are corners that once failed: the smallest fingertip of the ranges (1 mm,
whose tips 2 and 3 at (a) are only 0.094 mm apart), a short baton with a large fingertip (its
joints near their ±0.1 m limits), and a short baton with a half-size fingertip.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from hyperjump import problems
from hyperjump.planner.plan import PlanStatus, SegmentKind
from hyperjump.planner.registry import plan
from hyperjump.planner.verify import violations
from tests.paper import RTOL, paper_contacts
from tests.paths import BATON

#: The slow tier (a property test: a plan of one and two half turns per example).
pytestmark = pytest.mark.slow

PI = math.pi
LABELS = ["a", "b", "c", "d", "e", "f", "a'"]


@st.composite
def batons(draw) -> dict[str, float]:
    """A parameter set in the issue's ranges with r_f < h/π."""
    r_o = draw(st.floats(0.005, 0.03))
    r_f = draw(st.floats(0.2, 1.0)) * r_o
    h = draw(st.floats(max(3.0, 1.001 * PI * r_f / r_o), 20.0)) * r_o
    omega = draw(st.floats(0.2, 6.0))
    return {"r_o": r_o, "r_f": r_f, "h": h, "omega": omega}


def expected_contacts(r_o: float, r_f: float, half_turns: int) -> list[list[tuple]]:
    """(u_o, u_f) of every finger at every configuration between segments. In the second half
    turn the object has turned by π: the paper's coordinates with u_o's axial entry negated
    and its arc length moved by π r_o (§3.5: "after a second half-turn these positions are
    back where they started")."""
    paper = paper_contacts(r_o, r_f)
    out = [paper[label] for label in LABELS]
    if half_turns == 2:
        turned = {
            label: [(-c[0], c[1] + PI * r_o, c[2], c[3]) for c in paper[label]] for label in LABELS
        }
        out += [turned[label] for label in LABELS[1:]]
    return out


@settings(
    max_examples=5,
    derandomize=True,
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(values=batons())
@example(values={"r_o": 0.005, "r_f": 0.001, "h": 0.015, "omega": 6.0})
@example(values={"r_o": 0.027, "r_f": 0.02, "h": 0.081, "omega": 1.0})
@example(values={"r_o": 0.0078125, "r_f": 0.00390625, "h": 0.0234375, "omega": 1.0})
def test_the_baton_turns_with_the_papers_gait_and_contacts(values):
    overrides = {name: repr(value) for name, value in values.items()}
    r_o, r_f = values["r_o"], values["r_f"]
    for half_turns in (1, 2):
        problem = problems.load(BATON, overrides={**overrides, "half_turns": str(half_turns)})
        result = plan(problem, smooth=False)
        assert result.status is PlanStatus.PLANNED, (values, half_turns, result.reason)
        assert violations(problem, result) == []
        kinds = [s.kind for s in result.segments]
        assert kinds == [SegmentKind.VELOCITY, SegmentKind.JUMP] * 3 * half_turns
        released = [s.released for s in result.segments if s.released is not None]
        assert released == [2, 0, 1] * half_turns  # f3, f1, f2
        assert abs(result.object_angle) == pytest.approx(half_turns * PI, abs=1e-9)
        system = problem.system
        configurations = [result.segments[0].q[0]] + [s.q[-1] for s in result.segments]
        period = 2 * PI * r_o  # the object's v is periodic
        expected = expected_contacts(r_o, r_f, half_turns)
        for k, (q, contacts) in enumerate(zip(configurations, expected, strict=True)):
            for i, contact in enumerate(contacts):
                d = q[system.phi_slice(i)][:4] - np.array(contact)
                d[1] = (d[1] + period / 2) % period - period / 2
                assert np.abs(d).max() < RTOL * r_f, (values, half_turns, k, i, d / r_f)
