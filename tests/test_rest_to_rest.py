"""Plans a hand can execute (issue 17): every segment at rest at both ends, limits on the
whole trajectory, smoothing by default, ``--sample-rate``.

The baton's half turn (§3.5, the session's ``baton_plan``: the default plan, smoothed), the
ball's 1/6 turn (``problems/three_finger_ball.yaml``, with jumps of f3 and f2) and a task of
our own (the baton carried around a bar, ``tests/tasks/baton_bar.yaml``) are checked on a
1 ms grid of their trajectories (``planner.timing.interpolant.segment_states``, the values
``--sample-rate`` writes) and on the CSV ``--sample-rate`` writes, read back: joint rates
zero and continuous at every boundary, joint position, velocity and acceleration limits,
closure within 1e-9 and eq. 45 within 1e-8.
Tolerances: velocity limits (1 + 1e-9), acceleration limits (1 + 1e-6: a velocity segment's
accelerations are central differences along its path, ``DensePath``).
"""

import dataclasses
import math

import numpy as np
import pytest

from hyperjump import cli, problems
from hyperjump.models.tolerances import VELOCITY_LIMIT_RTOL
from hyperjump.planner.app.plan_files import read_csv, write_csv
from hyperjump.planner.plan import PlanStatus, SegmentKind
from hyperjump.planner.registry import plan
from hyperjump.planner.timing.interpolant import (
    SplinePath,
    fine_states,
    knot_accelerations,
    segment_states,
)
from hyperjump.planner.timing.resample import ResampleError, resample, uniform_times
from hyperjump.planner.timing.smooth import smooth_plan
from hyperjump.planner.timing.timelaw import law_from_rates, rest_guess, timing_nlp
from hyperjump.planner.verify import FINE_SAMPLES, trajectory_violations, violations
from tests.paths import BALL, BATON, TASKS, TEST_TASKS, variant

#: The grid the trajectories are checked on (s).
GRID = 1e-3


def without_smoothing(problem):
    """The task with ``planner: {smooth: false}``."""
    return dataclasses.replace(
        problem, settings=dataclasses.replace(problem.settings, smooth=False)
    )


@pytest.fixture(scope="module")
def baton_raw(baton_problem):
    """The baton's plan as velocity control found it (the task's ``smooth: false``)."""
    return plan(without_smoothing(baton_problem))


@pytest.fixture(scope="module")
def ball():
    problem = problems.load(BALL, overrides={"turns": "1/6"})
    return problem, plan(problem)


@pytest.fixture(scope="module")
def bar():
    """A task of our own with another goal: the baton carried 6 cm out of the page around a
    bar (``tests/tasks/baton_bar.yaml``: a translation along an object path OMPL planned,
    velocity segments only)."""
    problem = problems.load(TEST_TASKS / "baton_bar.yaml")
    return problem, plan(problem)


@pytest.fixture(
    params=[
        "baton",
        pytest.param("ball", marks=pytest.mark.slow),
        pytest.param("baton_bar", marks=pytest.mark.slow),
    ]
)
def default_plan(request):
    """(problem, plan) of one task as planned by default; only that task's plan is made (the
    ball and the bar plan anew, in the slow tier)."""
    if request.param == "baton":
        return request.getfixturevalue("baton_problem"), request.getfixturevalue("baton_plan")
    return request.getfixturevalue({"ball": "ball", "baton_bar": "bar"}[request.param])


def on_grid(segment, step=GRID):
    """Times every ``step`` s over the segment, its ends included."""
    count = max(2, math.ceil(segment.duration / step) + 1)
    return np.linspace(segment.t[0], segment.t[-1], count)


# ---------------------------------------------------------------- the default plans


def test_the_default_plans_are_smoothed_and_verified(default_plan):
    problem, result = default_plan
    assert result.status is PlanStatus.PLANNED, result.reason
    assert result.smoothing is not None
    assert len(result.smoothing.segments) == result.n_velocity_segments
    assert not result.smoothing.failed
    assert all(s.rest_to_rest for s in result.segments)
    assert all(record.iterations > 0 for record in result.smoothing.segments)
    assert violations(problem, result) == []


def test_joint_rates_are_zero_and_continuous_at_every_boundary(default_plan):
    """At rest at every mode switch: the joints and the contact coordinates (hence the
    object's twist) still at both ends of every segment, so the rates are continuous."""
    problem, result = default_plan
    system = problem.system
    for segment in result.segments:
        assert np.all(segment.theta_dot[[0, -1]] == 0)
        assert np.all(segment.q_dot[[0, -1]] == 0)
        twist = (
            system.extended_jacobian(segment.q[-1], 0) @ segment.q_dot[-1][system.finger_slice(0)]
        )
        assert np.all(np.asarray(twist, dtype=float) == 0)
    for a, b in zip(result.segments, result.segments[1:], strict=False):
        assert a.t[-1] == b.t[0]
        np.testing.assert_array_equal(a.q[-1], b.q[0])
        np.testing.assert_array_equal(a.theta_dot[-1], b.theta_dot[0])


@pytest.mark.slow
def test_limits_closure_and_eq45_on_a_1ms_grid(default_plan):
    problem, result = default_plan
    system = problem.system
    theta = system.theta_index
    v_max, a_max = problem.joint_velocity_limits, problem.joint_acceleration_limits
    joints = [j for f in system.fingers for j in f.chain.joints]
    lower, upper = np.array([j.lower for j in joints]), np.array([j.upper for j in joints])
    worst = {"closure": 0.0, "eq45": 0.0, "rate": 0.0, "acceleration": 0.0}
    for segment in result.segments:
        times = on_grid(segment)
        released = None
        if segment.kind is SegmentKind.JUMP:
            released = system.phi_slice(segment.released)
        q, q_dot, q_ddot = segment_states(segment, times, released)
        th = q[:, theta]
        assert np.all(th >= lower - 1e-12)
        assert np.all(th <= upper + 1e-12)
        worst["rate"] = max(worst["rate"], float(np.max(np.abs(q_dot[:, theta]) / v_max)))
        if segment.kind is SegmentKind.VELOCITY:
            worst["acceleration"] = max(
                worst["acceleration"], float(np.max(np.abs(q_ddot[:, theta]) / a_max))
            )
            for x, v in zip(q, q_dot, strict=True):
                worst["closure"] = max(
                    worst["closure"], np.abs(system.closure_compiled(x)[0]).max()
                )
                worst["eq45"] = max(worst["eq45"], np.abs(system.physical_compiled(x, v)[0]).max())
        else:  # a jump: constant acceleration between its samples, the samples hold them all
            worst["acceleration"] = max(
                worst["acceleration"], float(np.max(np.abs(segment.theta_ddot) / a_max))
            )
            keep = [i for i in range(system.m) if segment.in_contact[i]]
            held = problem.holding_subsystem(keep)
            T_vec = np.asarray(segment.T_PO[0]).ravel(order="F")
            for x in q[times < segment.t[-1]]:
                residual = held.pose_compiled(system.restrict(x, keep), T_vec)[0]
                worst["closure"] = max(worst["closure"], np.abs(residual).max())
    print(f"\n1 ms grid: {worst}")
    assert worst["closure"] <= 1e-9
    assert worst["eq45"] <= 1e-8
    assert worst["rate"] <= 1 + 1e-9
    assert worst["acceleration"] <= 1 + 1e-6


def test_the_smoothed_plan_keeps_the_configurations_velocity_control_found(
    baton_problem, baton_plan, baton_raw
):
    """Every segment starts and ends where the raw plan's does, bit for bit (so the paper's
    configurations a-f of ``test_search`` hold for the default plan); the velocity segments
    last longer (from rest, never faster than the goal's rate), the jumps as long."""
    assert baton_raw.smoothing is None
    assert not any(s.rest_to_rest for s in baton_raw.segments if s.kind is SegmentKind.VELOCITY)
    assert len(baton_plan.segments) == len(baton_raw.segments)
    for smooth, raw in zip(baton_plan.segments, baton_raw.segments, strict=True):
        assert smooth.kind is raw.kind
        np.testing.assert_array_equal(smooth.q[0], raw.q[0])
        np.testing.assert_array_equal(smooth.q[-1], raw.q[-1])
        if smooth.kind is SegmentKind.VELOCITY:
            assert smooth.duration > raw.duration
            assert np.abs(raw.theta_dot[-1]).max() > 0  # the raw plan switches modes moving
        else:
            assert smooth.duration == pytest.approx(raw.duration, rel=1e-12)
    assert baton_plan.smoothing.time_s > 0


def test_a_jumps_stored_accelerations_are_its_interpolants(baton_plan):
    """Two routes: ``rest_to_rest``'s exact accelerations and the cubic Hermite interpolant's
    at the samples (intervals longer than 1 ms; differences over shorter ones lose digits)."""
    theta = np.r_[0:3, 8:11, 16:19]
    for segment in (s for s in baton_plan.segments if s.kind is SegmentKind.JUMP):
        hermite = knot_accelerations(segment.t, segment.q[:, theta], segment.theta_dot)
        long = np.r_[False, np.diff(segment.t) > 1e-3]
        np.testing.assert_allclose(hermite[long], segment.theta_ddot[long], atol=1e-6)
        assert np.abs(segment.theta_ddot).max() > 0


# ---------------------------------------------------------------- failures


def test_a_segment_that_cannot_be_smoothed_makes_the_plan_infeasible(baton_problem, baton_raw):
    """No stretch allowed: from rest and back to rest the segment cannot last as long as it
    was planned at full speed; IPOPT says so, the plan is infeasible, nothing is replaced."""
    tight = dataclasses.replace(
        baton_problem,
        settings=dataclasses.replace(baton_problem.settings, smooth_max_stretch=1.0),
    )
    messages = []
    result = smooth_plan(tight, baton_raw, messages.append)
    assert result.status is PlanStatus.INFEASIBLE
    assert "smoothing failed" in result.reason
    assert "IPOPT" in result.reason
    assert "Infeasible_Problem_Detected" in result.reason
    assert len(result.smoothing.failed) == 3
    assert all(not r.kept for r in result.smoothing.segments)
    kept = smooth_plan(tight, baton_raw, messages.append, fallback=True)
    assert kept.status is PlanStatus.PLANNED
    assert all(r.kept for r in kept.smoothing.segments)
    velocity = [s for s in kept.segments if s.kind is SegmentKind.VELOCITY]
    assert not any(s.rest_to_rest for s in velocity)
    assert violations(tight, kept) == []  # the raw segments are what they always were


@pytest.mark.slow
def test_smooth_fallback_on_the_command_line(tmp_path, capsys):
    task = variant(BATON, tmp_path, lambda d: d["planner"].update(smooth_max_stretch=1))
    assert cli.main(["plan", str(task), "--quiet"]) == 2
    captured = capsys.readouterr()
    assert "smoothing failed" in captured.err
    assert "IPOPT" in captured.err
    assert cli.main(["plan", str(task), "--quiet", "--smooth-fallback"]) == 0
    out = capsys.readouterr().out
    assert "0 of 3 velocity segments at rest" in out
    assert "3 kept as planned" in out


def test_verify_finds_a_trajectory_beyond_the_acceleration_limits(baton_problem, baton_plan):
    slower = dataclasses.replace(
        baton_problem, joint_acceleration_limits=baton_problem.joint_acceleration_limits / 2
    )
    found = violations(slower, baton_plan)
    assert found
    assert all("acceleration limit" in f for f in found)
    moving = dataclasses.replace(
        baton_plan.segments[0], theta_dot=baton_plan.segments[0].theta_dot + 1e-6
    )
    assert any("not at rest" in f for f in trajectory_violations(baton_problem, moving))


def test_verify_finds_a_trajectory_beyond_a_joint_limit(baton_problem, baton_plan):
    """The fine grid's joint check names the joint and how far it goes past its limit (the
    margins of ``models.limits.joint_margin_values``)."""
    system = baton_problem.system
    jump = next(s for s in baton_plan.segments if s.kind is SegmentKind.JUMP)
    assert trajectory_violations(baton_problem, jump) == []
    joint = system.fingers[0].chain.joints[0]
    k = int(system.theta_slice(0).start)
    q = jump.q.copy()
    q[:, k] += joint.upper - q[:, k].min() + 0.01  # every sample 0.01 or more past the limit
    found = trajectory_violations(baton_problem, dataclasses.replace(jump, q=q))
    beyond = [f for f in found if "beyond its joint limit" in f]
    assert len(beyond) == 1
    assert f"joint {joint.name} beyond its joint limit by" in beyond[0]
    excess = float(beyond[0].rsplit(" by ", 1)[1])
    assert excess >= 0.01


# ---------------------------------------------------------------- the time law


def test_the_time_law_of_a_straight_path_is_the_fastest_trapezoid():
    """θ(s) = s d on s ∈ [0, 1]: with w = 0 the fastest law under |θ̇| ≤ v, |θ̈| ≤ a and
    ṡ ≤ 1 is the trapezoid of T = 1/V + V/A (V = 1, A = 2.5: it accelerates over s ∈ [0,
    0.2], two of the ten intervals), up to the limit margin (1e-3); w > 0 is slower and
    gentler."""
    d = np.array([0.5, -0.25])
    s = np.linspace(0.0, 1.0, 11)
    path = SplinePath(s, 1.0, s[:, None] * d[None, :])
    v_max, a_max = np.array([2.0, 2.0]), 2.5 * np.abs(d)
    nlp = timing_nlp(10, 2)
    points = nlp.points(s)
    _, d1, d2 = path(points)
    guess = rest_guess(s, 1.0, 1.0)
    fast = nlp.solve(s, 1.0, d1, d2, v_max, a_max, 0.0, 10.0, guess)
    assert fast.success, fast.ipopt_status
    assert 1.4 <= fast.law.duration <= 1.4 * (1 + 2e-3)
    assert fast.law.rate[0] == fast.law.rate[-1] == 0
    assert np.all(np.abs(fast.law.accel[:, None] * d) <= a_max * (1 + 1e-9))
    gentle = nlp.solve(s, 1.0, d1, d2, v_max, a_max, 10.0, 10.0, guess)
    assert gentle.success
    assert gentle.law.duration > fast.law.duration
    assert gentle.effort < fast.effort


def test_a_time_law_is_consistent_in_time():
    """s(t) from ``law_from_rates``: its rate is the derivative of s, its acceleration that
    of the rate (central differences, step 1e-6 s), and it reaches the grid's end at T."""
    law = law_from_rates(np.array([0.0, 0.1, 0.3, 0.4]), np.array([0.0, 0.8, 0.5, 0.0]))
    assert law.s[-1] == 0.4
    t = np.linspace(1e-5, law.duration - 1e-5, 50)
    _s, rate, accel = law(t)
    h = 1e-6
    np.testing.assert_allclose((law(t + h)[0] - law(t - h)[0]) / (2 * h), rate, atol=1e-6)
    inside = np.min(np.abs(t[:, None] - law.t[None, :]), axis=1) > 2 * h
    np.testing.assert_allclose(
        ((law(t + h)[1] - law(t - h)[1]) / (2 * h))[inside], accel[inside], atol=1e-5
    )
    assert law(np.array([law.duration]))[0][0] == 0.4


# ---------------------------------------------------------------- --sample-rate


@pytest.mark.slow
def test_sample_rate_500_gives_uniform_times_and_the_trajectorys_values(
    baton_problem, baton_plan, tmp_path
):
    written = resample(baton_problem, baton_plan, 500.0)
    path = tmp_path / "plan.csv"
    write_csv(written, path)
    back = read_csv(path)
    t = np.concatenate([s.t for s in back.segments])
    t0, t_end = baton_plan.segments[0].t[0], baton_plan.segments[-1].t[-1]
    np.testing.assert_array_equal(t, t0 + np.arange(t.size) / 500.0)
    assert t[-1] >= t_end > t[-2]  # at rest at the end: held there
    theta = baton_problem.system.theta_index
    for original, row in zip(baton_plan.segments, back.segments, strict=True):
        released = None
        if original.kind is SegmentKind.JUMP:
            released = baton_problem.system.phi_slice(original.released)
        inside = np.minimum(row.t, original.t[-1])
        q, q_dot, q_ddot = segment_states(original, inside, released)
        np.testing.assert_array_equal(row.q, q)
        np.testing.assert_array_equal(
            row.theta_dot[row.t <= original.t[-1]], q_dot[:, theta][row.t <= original.t[-1]]
        )
        np.testing.assert_array_equal(
            row.theta_ddot[row.t <= original.t[-1]], q_ddot[:, theta][row.t <= original.t[-1]]
        )
    assert uniform_times(0.0, 1.0, 500.0, past_end=False).size == 501


def test_a_rate_that_is_not_positive_or_skips_a_segment_is_refused(
    baton_problem, baton_plan, capsys
):
    assert cli.main(["plan", str(BATON), "--sample-rate", "0", "--quiet"]) == 1
    assert "positive rate" in capsys.readouterr().err
    # the rate of the CSV's rows: without --out it would do nothing, so it is refused at once
    assert cli.main(["plan", str(BATON), "--sample-rate", "500", "--quiet"]) == 1
    assert "expected --out PLAN.csv with it" in capsys.readouterr().err
    with pytest.raises(ResampleError, match="less than the sampling period"):
        resample(baton_problem, baton_plan, 1.0)  # the jumps last about 0.5 s


# ---------------------------------------------------------------- the written CSV at 1 kHz


#: The rate each default plan is written at and checked (Hz): 1 kHz for the issue's two; the
#: baton around the bar at 250 Hz (its 1 ms grid is checked in memory above; its rows are
#: slower to write, every one checked against the bar).
WRITTEN_RATE = {"baton": 1000.0, "ball": 1000.0, "baton_bar": 250.0}


def written_at(problem, result, path, rate=1000.0):
    """The plan as ``plan --sample-rate RATE --out PATH`` writes it, read back."""
    write_csv(resample(problem, result, rate), path)
    return read_csv(path)


def rate_jumps(problem, back):
    """The largest |Δθ̇_j| / (a_j Δt) between consecutive rows of a plan read back (at most 1
    when the joint rates are continuous with |θ̈_j| <= a_j in between: the mean value
    theorem), across segment boundaries too."""
    t = np.concatenate([s.t for s in back.segments])
    rates = np.concatenate([s.theta_dot for s in back.segments])
    steps = problem.joint_acceleration_limits * np.diff(t)[:, None]
    return float(np.max(np.abs(np.diff(rates, axis=0)) / steps))


def check_written(problem, result, path, rate):
    """The written plan at ``rate``: uniform times; on every row the joint position, velocity
    and acceleration limits, closure <= 1e-9 (recomputed from a velocity row's configuration;
    a jump's column: the held fingers), eq. 45 <= 1e-8 (its column: the CSV has no contact
    rates) and every other limit (the margins); the joint rates continuous from row to row,
    zero at the first and last."""
    back = written_at(problem, result, path, rate)
    assert len(back.segments) == len(result.segments)
    system = problem.system
    joints = [j for f in system.fingers for j in f.chain.joints]
    lower, upper = np.array([j.lower for j in joints]), np.array([j.upper for j in joints])
    t = np.concatenate([s.t for s in back.segments])
    np.testing.assert_array_equal(t, result.segments[0].t[0] + np.arange(t.size) / rate)
    theta = np.concatenate([s.q[:, system.theta_index] for s in back.segments])
    theta_dot = np.concatenate([s.theta_dot for s in back.segments])
    theta_ddot = np.concatenate([s.theta_ddot for s in back.segments])
    assert np.all(theta >= lower - 1e-12)
    assert np.all(theta <= upper + 1e-12)
    assert np.max(np.abs(theta_dot) / problem.joint_velocity_limits) <= 1 + 1e-9
    assert np.max(np.abs(theta_ddot) / problem.joint_acceleration_limits) <= 1 + 1e-6
    assert np.all(theta_dot[[0, -1]] == 0)
    assert rate_jumps(problem, back) <= 1 + 1e-6
    closure = max(float(s.closure_residual.max()) for s in back.segments)
    rolling = max(float(s.rolling_residual.max()) for s in back.segments)
    for segment in (s for s in back.segments if s.kind is SegmentKind.VELOCITY):
        for x in segment.q:
            closure = max(closure, float(np.abs(system.closure_compiled(x)[0]).max()))
    assert closure <= 1e-9
    assert rolling <= 1e-8
    assert min(float(s.min_margin.min()) for s in back.segments) >= -1e-9


@pytest.mark.slow
def test_the_written_plans_keep_the_limits_and_are_continuous(request, default_plan, tmp_path):
    problem, result = default_plan
    rate = WRITTEN_RATE[request.node.callspec.params["default_plan"]]
    check_written(problem, result, tmp_path / "plan.csv", rate)


@pytest.mark.slow
def test_the_raw_plan_written_at_1khz_jumps_in_its_joint_rates(baton_problem, baton_raw, tmp_path):
    """The same check of continuity fails on the unsmoothed plan (``--no-smooth``; its first
    segment and jump): its joint rates jump at the mode switch (by about 0.01 m/s, the rolling
    rate, from the velocity segment's last row to the jump's first) by more than the
    acceleration limits (10 m/s²) allow in 1 ms."""
    head = dataclasses.replace(baton_raw, segments=baton_raw.segments[:2])
    back = written_at(baton_problem, head, tmp_path / "raw.csv")
    assert rate_jumps(baton_problem, back) > 1 + 1e-2


@pytest.mark.slow
def test_the_task_of_our_own_is_smoothed_by_default(bar):
    """The baton around the bar (``bar``; checked with the default plans above): smoothed by
    default, every one of its velocity segments from rest to rest."""
    problem, result = bar
    assert problem.settings.smooth
    assert result.status is PlanStatus.PLANNED, result.reason
    assert result.smoothing is not None
    assert not result.smoothing.failed
    assert len(result.smoothing.segments) == result.n_velocity_segments >= 2
    assert result.n_velocity_segments == len(result.segments)


@pytest.mark.slow
def test_a_sampled_path_that_rings_after_a_corner_keeps_its_velocity_limit(tmp_path):
    """The baton with adhesive contacts (a within-mode plan: OMPL's samples, at the joint
    velocity limit along straight pieces, timed along their cubic spline, ``SplinePath``) at a
    binding limit of 1e-4 m/s: after the corners of the samples the spline's dθ/ds rings up to
    8% above the samples' slopes between the points where the time law imposes the limit.
    Before the time law's grid was refined there, ``verify`` refused the smoothed segment; now
    the plan is planned and keeps the limit on verify's fine grid and on a finer one."""
    path = variant(
        TASKS / "baton_adhesive.yaml",
        tmp_path,
        lambda data: data.update(joint_velocity_limits=1e-4),
    )
    problem = problems.load(path)
    raw = plan(without_smoothing(problem))
    result = smooth_plan(problem, raw)
    assert result.status is PlanStatus.PLANNED, result.reason
    assert violations(problem, result) == []
    (segment,) = result.segments
    assert segment.rest_to_rest
    assert result.smoothing.segments[0].nodes > len(raw.segments[0].t)  # refined
    v_max = np.asarray(problem.joint_velocity_limits)
    theta = problem.system.theta_index
    for per_interval in (FINE_SAMPLES, 64):
        _, _, q_dot, _ = fine_states(segment, per_interval)
        peak = np.abs(q_dot[..., theta]).max(axis=(0, 1))
        assert np.all(peak <= v_max * (1 + VELOCITY_LIMIT_RTOL)), peak / v_max
