"""models/clearance.py: the compiled distances of round collision shapes, against FCL's scene
(two routes), and Problem.solidity built on them."""

import casadi as ca
import numpy as np
import pytest

from hyperjump import problems
from hyperjump.models.clearance import segment_distance
from hyperjump.models.geometry import segment_segment_distance
from tests.paths import BALL, BATON, TEST_TASKS


def test_the_casadi_segment_distance_equals_the_numpy_one():
    rng = np.random.default_rng(3)
    p0, p1, q0, q1 = (ca.SX.sym(n, 3) for n in ("p0", "p1", "q0", "q1"))
    args = [p0, p1, q0, q1]
    kinds = {
        (a, b): ca.Function("d", args, [segment_distance(*args, a, b)])
        for a in (False, True)
        for b in (False, True)
    }
    for _ in range(300):
        a0, a1, b0, b1 = (rng.normal(size=3) for _ in range(4))
        if rng.uniform() < 0.2:
            b1 = b0 + (a1 - a0)  # parallel
        for (point_a, point_b), f in kinds.items():
            x1 = a0 if point_a else a1
            y1 = b0 if point_b else b1
            expected = segment_segment_distance(a0, x1, b0, y1)[0]
            assert float(f(a0, x1, b0, y1)) == pytest.approx(expected, abs=1e-13)


@pytest.mark.parametrize("task", [BATON, BALL, TEST_TASKS / "four_finger_ball.yaml"])
def test_problem_solidity_equals_the_fcl_scene(task):
    """At the start and at random joint values: the compiled route and FCL's scene give the
    same margin and the same pair."""
    problem = problems.load(task)
    rng = np.random.default_rng(4)
    scene = problem.collision_scene()
    evaluator = problem.limit_evaluator()
    q0 = np.array(problem.q0)
    for k in range(25):
        q = q0.copy()
        if k:
            q[problem.system.theta_index] += rng.normal(
                scale=0.02, size=problem.system.theta_index.size
            )
        T_PO = np.asarray(problem.T_PO0)
        problem.pose_scene(scene, q, T_PO)
        fcl = evaluator.solidity(scene)
        compiled = problem.solidity(q, T_PO)
        assert compiled.value == pytest.approx(fcl.value, abs=1e-9)
        if abs(compiled.value - fcl.value) < 1e-12:
            continue
        assert compiled.where == fcl.where


def test_a_finger_in_transit_keeps_the_clearance_from_the_object():
    """The baton at (a): every fingertip touches the object (an intended contact, margin
    +1e-6); with f2 in transit its contact counts as a pair that must keep the clearance."""
    problem = problems.load(BATON)
    q = np.array(problem.q0)
    assert problem.solidity(q).value == pytest.approx(1e-6, abs=1e-12)
    moving = problem.solidity(q, transit=1)
    assert moving.value == pytest.approx(-1e-4, abs=1e-12)
    assert moving.where == "f2-object"
    assert moving.limit.fingers == (1,)
    only = problem.solidity(q, transit=1, bodies=["f3"])
    assert only.where != "f2-object"
