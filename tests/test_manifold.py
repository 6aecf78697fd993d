"""OMPL on the closure manifold: the constraint, the three spaces, seeded sampling; the one
RRTConnect set-up (``rrt_connect``).

The case is the re-engagement of finger 3 at configuration b of the baton (§3.5): the object
is held still by fingers 1 and 2, finger 3's joints and contact coordinates (8 numbers) must
close onto the object (6 equations), and the new three-finger grasp must be in form closure.
"""

import itertools
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from hyperjump.models.examples import BATON_DEFAULT, PI
from hyperjump.planner.search.manifold import (
    SPACES,
    box_space,
    project_batch,
    rrt_connect,
    sample_manifold,
    sample_projected,
    seed_ompl,
)
from tests.paper import (
    configuration_from_paper,
    reengagement_batch,
    reengagement_case,
    reengagement_constraint,
)

#: Central-difference step (m or rad) and the tolerance it supports for the pose Jacobian.
FD_STEP = 1e-7
FD_TOL = 1e-7
#: States returned by the sampler satisfy the constraint to this (m or rad).
ON_MANIFOLD = 1e-9

R_O, R_F, _, _ = BATON_DEFAULT


@pytest.fixture(scope="module")
def reengagement():
    return reengagement_case()


def test_pose_jacobian_against_finite_differences(reengagement):
    case = reengagement
    f3, T_PO = case["finger3"], case["T_PO"]
    rng = np.random.default_rng(0)
    x = case["x_b"] + rng.normal(size=8) * 1e-3
    dx = rng.normal(size=8)
    measured = f3.pose_residual(x + FD_STEP * dx, T_PO) - f3.pose_residual(x - FD_STEP * dx, T_PO)
    _, J = f3.pose_compiled(x, T_PO.ravel(order="F"))
    np.testing.assert_allclose(measured / (2 * FD_STEP), J @ dx, atol=FD_TOL)


def test_constraint_callbacks_write_the_kernel_values(reengagement):
    case = reengagement
    constraint = reengagement_constraint(case)
    x = case["x_b"] + 1e-3
    out, jac = np.zeros(6), np.zeros((6, 8))
    constraint.function(x, out)
    constraint.jacobian(x, jac)
    np.testing.assert_allclose(out, case["finger3"].pose_residual(x, case["T_PO"]), atol=1e-15)
    np.testing.assert_allclose(jac, case["finger3"].pose_compiled(x, case["T_PO"].ravel("F"))[1])


def test_the_papers_reengagement_c_is_on_the_manifold_and_valid(reengagement):
    """Eq. 72 with ψ_3 = -π/2 (correction 11) closes onto the object held at b."""
    case = reengagement
    system = case["system"]
    contacts = [
        ((PI * R_F / 6, R_O * PI), (0, PI * R_F / 6)),
        ((PI * R_F / 6, 0), (0, -PI * R_F / 6)),
        ((-PI * R_F / 2, R_O * PI), (0, -PI * R_F / 2)),  # eq. 72
    ]
    q_c = configuration_from_paper(
        system, case["q_a"], -PI / 3, contacts, (-PI / 2, PI / 2, -PI / 2)
    )
    x_c = system.restrict(q_c, [2])
    assert np.abs(case["finger3"].pose_residual(x_c, case["T_PO"])).max() < 1e-15
    assert case["valid"](x_c)
    translation = x_c[:3] - case["x_b"][:3]  # correction 10: [-√3, 0, 1](r_o + r_f)
    np.testing.assert_allclose(translation, np.array([-np.sqrt(3), 0, 1]) * (R_O + R_F), atol=1e-15)


@pytest.mark.parametrize("space", SPACES)
def test_sampled_reengagements_are_on_the_manifold_and_valid(reengagement, space):
    case = reengagement
    result = sample_manifold(
        reengagement_constraint(case),
        case["lower"],
        case["upper"],
        case["valid"],
        5,
        anchors=[case["x_b"]],
        space=space,
        max_attempts=2000,
    )
    assert len(result.states) >= 1, f"{space}: no valid sample in {result.attempts} attempts"
    for x in result.states:
        assert np.abs(case["finger3"].pose_residual(x, case["T_PO"])).max() < ON_MANIFOLD
        assert np.all(x >= case["lower"])
        assert np.all(x <= case["upper"])
        assert case["valid"](x)
    assert result.max_residual < ON_MANIFOLD


def test_bad_space_and_bounds(reengagement):
    case = reengagement
    with pytest.raises(ValueError, match="expected one of projected, atlas, tangent_bundle"):
        sample_manifold(
            reengagement_constraint(case),
            case["lower"],
            case["upper"],
            case["valid"],
            1,
            anchors=[case["x_b"]],
            space="flat",
        )
    with pytest.raises(ValueError, match="expected at least one anchor"):
        sample_manifold(
            reengagement_constraint(case),
            case["lower"],
            case["upper"],
            case["valid"],
            1,
            space="atlas",
        )
    with pytest.raises(ValueError, match="lower < upper"):
        sample_manifold(
            reengagement_constraint(case), case["upper"], case["lower"], case["valid"], 1
        )


_SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    from hyperjump.planner.search.manifold import sample_manifold, seed_ompl
    from tests.paper import reengagement_case, reengagement_constraint
    seed_ompl(int(sys.argv[1]))
    case = reengagement_case()
    constraint = reengagement_constraint(case)
    result = sample_manifold(constraint, case["lower"], case["upper"], case["valid"], 3)
    states = result.states
    sys.stdout.write(states.tobytes().hex())
    """
)


@pytest.mark.slow
def test_sampling_is_deterministic_per_seed():
    """The same seed gives the same samples in fresh processes, another seed others."""

    def run(seed):
        return subprocess.run(
            [sys.executable, "-c", _SCRIPT, str(seed)],
            capture_output=True,
            text=True,
            check=True,
            timeout=120,
        ).stdout

    first, second, other = run(11), run(11), run(12)
    assert first
    assert first == second
    assert first != other


# ---------------------------------------------------------------- the batched projected sampler


def _ambient(case, k, seed=0):
    lower, upper = case["lower"], case["upper"]
    return lower + (upper - lower) * np.random.default_rng(seed).random((k, 8))


def test_the_batch_kernel_is_the_pose_kernel_at_every_row(reengagement):
    """Two routes: the mapped kernel on 100 rows (more than one batch, the last one padded)
    and ``pose_compiled`` row by row."""
    case = reengagement
    X = _ambient(case, 100)
    F, J = reengagement_batch(case)(X)
    T_vec = case["T_PO"].ravel(order="F")
    for x, f, j in zip(X, F, J, strict=True):
        r, dr = case["finger3"].pose_compiled(x, T_vec)
        np.testing.assert_array_equal(f, r)
        np.testing.assert_array_equal(j, dr)


def test_a_batched_newton_step_is_ompls(reengagement):
    """Two routes: one step of ``project_batch`` (minimum-norm, by QR) and one step of OMPL's
    own ``Constraint::project`` (by SVD) from the same 60 random points of the box agree to
    rounding. (Whole projections from far-away points are not compared: Newton's method there
    amplifies rounding until equally good answers differ.)"""
    from ompl import base as ob

    from hyperjump.models.tolerances import PROJECTION_TOL

    case = reengagement
    X = _ambient(case, 60, seed=3)
    stepped, _ = project_batch(reengagement_batch(case), X, PROJECTION_TOL, 1)
    constraint = reengagement_constraint(case)
    constraint.setTolerance(PROJECTION_TOL)
    constraint.setMaxIterations(1)
    space = ob.ProjectedStateSpace(ob.RealVectorStateSpace(8), constraint)
    state = space.allocState()
    for x, y in zip(X, stepped, strict=True):
        state.copy([float(v) for v in x])
        constraint.project(state)
        ompl = np.array([state[i] for i in range(8)])
        step = np.abs(ompl - x).max()
        assert np.abs(y - ompl).max() <= 1e-9 * step, (x, y, ompl)  # to rounding of the step


def test_batched_samples_are_on_the_manifold_inside_and_valid(reengagement):
    case = reengagement

    def draw():
        rng = np.random.default_rng(1)
        return sample_projected(
            reengagement_batch(case),
            case["lower"],
            case["upper"],
            case["valid"],
            5,
            rng,
            max_attempts=2000,
        )

    result = draw()
    assert len(result.states) == 5, result.attempts
    for x in result.states:
        assert np.abs(case["finger3"].pose_residual(x, case["T_PO"])).max() < ON_MANIFOLD
        assert np.all(x > case["lower"])
        assert np.all(x < case["upper"])
        assert case["valid"](x)
    again = draw()
    np.testing.assert_array_equal(again.states, result.states)
    assert again.attempts == result.attempts


def test_the_batched_sampler_stops_at_its_budget(reengagement):
    case = reengagement
    result = sample_projected(
        reengagement_batch(case),
        case["lower"],
        case["upper"],
        lambda x: False,
        3,
        np.random.default_rng(0),
        max_attempts=150,
    )
    assert len(result.states) == 0
    assert result.attempts == 150


# ---------------------------------------------------------------- rrt_connect


def _read_xy(state) -> np.ndarray:
    return np.array([state[0], state[1]])


def _place_xy(state, x: np.ndarray) -> None:
    state[0], state[1] = float(x[0]), float(x[1])


def _beside_the_wall(x: np.ndarray) -> bool:
    """Clear of a wall x in (0.45, 0.55), y < 0.8 in the unit square."""
    return not (0.45 < x[0] < 0.55 and x[1] < 0.8)


def _straight_clear(a: np.ndarray, b: np.ndarray) -> bool:
    return all(_beside_the_wall(a + t * (b - a)) for t in np.linspace(0.0, 1.0, 200))


def test_rrt_connect_goes_around_a_wall_the_same_way_after_the_same_seed():
    start, goal = np.array([0.1, 0.1]), np.array([0.9, 0.1])
    paths = []
    for _ in range(2):
        seed_ompl(5)
        path = rrt_connect(
            box_space(np.zeros(2), np.ones(2)),
            _read_xy,
            _beside_the_wall,
            _place_xy,
            start,
            goal,
            5.0,
            motion=_straight_clear,
            simplify=True,
        )
        assert path is not None
        np.testing.assert_array_equal(path[0], start)
        np.testing.assert_array_equal(path[-1], goal)
        assert all(_straight_clear(a, b) for a, b in itertools.pairwise(path))
        assert max(x[1] for x in path) >= 0.8  # over the wall
        paths.append(np.array(path))
    np.testing.assert_array_equal(paths[0], paths[1])


def test_rrt_connect_gives_up_when_its_budget_is_spent():
    checks = [0]

    def blocked(x: np.ndarray) -> bool:  # a wall across the whole square
        checks[0] += 1
        return not 0.45 < x[0] < 0.55

    seed_ompl(5)
    path = rrt_connect(
        box_space(np.zeros(2), np.ones(2)),
        _read_xy,
        blocked,
        _place_xy,
        np.array([0.1, 0.5]),
        np.array([0.9, 0.5]),
        lambda: checks[0] >= 500,
        resolution=0.01,
    )
    assert path is None
    assert checks[0] >= 500
