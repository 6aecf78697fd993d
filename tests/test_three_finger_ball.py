"""A Stanford/JPL-style hand (three fingers of three revolute joints, hemispherical tips)
turns a ball about the vertical: the planner on a task unlike the baton.

The full turn (``problems/three_finger_ball.yaml`` as written, 2π, seed 0) is 75 segments: 38
velocity segments, each ended by a pip joint's limit (the last by the goal), and 37 jumps, the
fingers released mostly in the order f3, f2, f1; it plans in under a minute (its time is in
BENCHMARKS.md, from ``benchmarks/bench_plan.py``). The test plans 54° of it
(``turns=0.15``): the first segment ends at f3's pip joint limit, then jumps of f3 and f2 (in
that order, each released because its own joint limit ended the segment before) let the turn
go on.
"""

import math

import numpy as np
import pytest

from hyperjump import cli, problems
from hyperjump.models import se3
from hyperjump.planner.plan import PlanStatus, SegmentKind
from hyperjump.planner.registry import plan
from tests.paths import TASKS

BALL = TASKS / "three_finger_ball.yaml"


@pytest.fixture(scope="module")
def short_turn():
    problem = problems.load(BALL, overrides={"turns": 0.15})
    return problem, plan(problem)


def test_the_task_checks(capsys):
    assert cli.main(["check", str(BALL)]) == 0
    assert "18 of 18" in capsys.readouterr().out


@pytest.mark.slow
def test_the_ball_turns_by_the_goal_with_jumps(short_turn):
    """The plan as it is (seed 0): velocity control turns the ball until f3's pip joint
    reaches its limit; f3, the finger of that limit, is released first (``release_order``
    tries the fingers of the limit that ended the segment before the others) and re-engaged;
    the turn goes on until f2's pip joint reaches its limit, f2 is released the same way, and
    the last segment reaches the goal. Each jump lifts only the released finger."""
    problem, result = short_turn
    assert result.status is PlanStatus.PLANNED, result.reason
    kinds = [s.kind for s in result.segments]
    V, J = SegmentKind.VELOCITY, SegmentKind.JUMP
    assert kinds == [V, J, V, J, V]
    assert result.n_jumps == 2
    assert [str(s.event) for s in result.segments[::2]] == ["joint:f3_pip", "joint:f2_pip", "goal"]
    assert [s.released for s in result.segments] == [None, 2, None, 1, None]  # f3, f2
    for segment in result.segments:
        expected = [i != segment.released for i in range(len(result.finger_names))]
        assert list(np.asarray(segment.in_contact, dtype=bool)) == expected
    goal = problem.goal.target_pose(np.asarray(problem.T_PO0))
    final = result.segments[-1].T_PO[-1]
    error = se3.log(se3.inverse(goal) @ final)
    assert np.abs(error[3:]).max() < 1e-6  # rad
    assert np.abs(error[:3]).max() < 1e-9  # m
    assert result.object_angle == pytest.approx(0.15 * 2 * math.pi, abs=1e-9)


@pytest.mark.slow
def test_every_limit_and_residual_along_the_plan(short_turn):
    _, result = short_turn
    low, where = result.min_margin()
    assert low >= -1e-12, where
    assert result.max_closure_residual < 1e-9
    assert result.max_rolling_residual < 1e-9
