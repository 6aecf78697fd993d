"""The baton for other parameters, drawn at random in issue 12's ranges (object radii 5-30 mm,
fingertip radii 0.2-1.0 times the object's, lengths 3-20 radii, rates 0.2-6 rad/s; the first
six draws of a seeded generator, none left out): one and two half turns are planned, every
limit verified by the planner, the goal reached, the first half turn with the paper's jumps
in the paper's order (f3, f1, f2).

Not every draw gives the paper's contact coordinates (eqs. 53-86) everywhere: with a large
fingertip (draws 1 and 4) finger 1 re-engages at d elsewhere on its patch, valid but not eq.
79's point, and two half turns take one more jump of it. Where the paper's coordinates come
out is pinned for two parameter sets in tests/test_search.py. Some corners of the issue's
ranges cannot take the paper's grasp as the task writes it: a baton shorter than about π r_f;
fingertips of ~1.2 mm and less, whose tips 2 and 3 at (a) are only (2π/3 - 2) r_f apart
against the task's 0.1 mm clearance; large radii against the task's ±0.1 m joint limits.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hyperjump import problems
from hyperjump.planner.plan import PlanStatus
from hyperjump.planner.registry import plan
from hyperjump.planner.verify import violations
from tests.paths import BATON


def _draws(n: int) -> list[dict[str, float]]:
    rng = np.random.default_rng(0)
    out = []
    for _ in range(n):
        r_o = rng.uniform(0.005, 0.03)
        r_f = rng.uniform(0.2, 1.0) * r_o
        h = rng.uniform(3, 20) * r_o
        out.append({"r_o": r_o, "r_f": r_f, "h": h, "omega": rng.uniform(0.2, 6)})
    return out


#: The six draws, and a short baton with a half-size fingertip whose two half turns used to
#: end infeasible at the goal (no jump could leave the hand ready to continue).
CASES = [*_draws(6), {"r_o": 0.0078125, "r_f": 0.00390625, "h": 0.0234375, "omega": 1.0}]


@pytest.mark.parametrize("values", CASES, ids=[f"draw{k}" for k in range(6)] + ["short"])
@pytest.mark.parametrize("half_turns", [1, 2])
def test_the_baton_turns_with_the_papers_jumps(values, half_turns):
    overrides = {name: repr(value) for name, value in values.items()}
    problem = problems.load(BATON, overrides={**overrides, "half_turns": str(half_turns)})
    result = plan(problem, smooth=False)
    assert result.status is PlanStatus.PLANNED, result.reason
    assert violations(problem, result) == []
    released = [s.released for s in result.segments if s.released]
    assert released[:3] == ["f3", "f1", "f2"]
    assert abs(result.object_angle) == pytest.approx(half_turns * math.pi, abs=1e-9)
