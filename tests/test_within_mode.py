"""A parallel mechanism (§3.3.2 adhesive contacts): the baton hand carries the baton around a
bar by searching its closure manifold with OMPL, not by velocity control."""

import numpy as np
import pytest

from hyperjump import problems
from hyperjump.models import se3
from hyperjump.planner.plan import PlanStatus
from hyperjump.planner.registry import plan
from tests.paths import TASKS

TASK = TASKS / "baton_adhesive.yaml"


@pytest.fixture(scope="module")
def carried():
    problem = problems.load(TASK)
    return problem, plan(problem)


@pytest.mark.slow
def test_the_baton_reaches_the_goal_pose(carried):
    problem, result = carried
    assert result.status is PlanStatus.PLANNED, result.reason
    (segment,) = result.segments
    error = se3.log(se3.inverse(np.asarray(problem.goal.T_PO)) @ segment.T_PO[-1])
    assert np.abs(error).max() < 1e-9


@pytest.mark.slow
def test_the_contacts_do_not_move_and_the_chain_stays_closed(carried):
    problem, result = carried
    (segment,) = result.segments
    system = problem.system
    for i in range(system.m):
        np.testing.assert_array_equal(
            segment.q[:, system.phi_slice(i)],
            np.repeat(segment.q[:1, system.phi_slice(i)], len(segment.t), 0),
        )
    assert segment.closure_residual.max() < 1e-9
    assert result.min_margin()[0] >= -1e-12


@pytest.mark.slow
def test_the_straight_path_would_hit_the_bar_and_the_plan_goes_around(carried):
    problem, result = carried
    (segment,) = result.segments
    system = problem.system
    scene = problem.collision_scene()

    def clear(q):
        scene.set_poses(problem.body_poses(q, system.extended_compiled(q)[0][:, :4]))
        return scene.solidity().ok

    straight = [(1 - a) * segment.q[0] + a * segment.q[-1] for a in np.linspace(0, 1, 41)]
    assert not all(clear(q) for q in straight)
    assert all(clear(q) for q in segment.q)
    detour = np.abs(segment.T_PO[:, 2, 3]).max()  # palm z: over or under the bar
    assert detour > 0.01 + problem.parameters["r_o"]


def test_a_goal_beyond_the_joint_limits_is_infeasible(tmp_path):
    path = tmp_path / "far.yaml"
    path.write_text(TASK.read_text().replace("travel: 0.06", "travel: 0.3"))
    result = plan(problems.load(path))
    assert result.status is PlanStatus.INFEASIBLE
    assert "beyond their limits" in result.reason or "out of reach" in result.reason
