"""Smoothing a plan: every velocity segment timed from rest to rest along its own path.

``smooth_plan`` keeps each velocity segment's path (``Segment.path``, velocity control's: closed
(eq. 35), rolling (eq. 45), inside the joint limits and the contact patches at every point of
it) and gives it a time law s(t) from rest to rest (``planner.timing.timelaw``) within the
joint velocity and acceleration limits. Jumps are at rest at both ends already
(``planner.timing.rest_to_rest``): they are moved in time only.

Conventions: SI units, radians; times in s.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hyperjump.models.tolerances import (
    TIME_LAW_CHECK_POINTS,
    TIME_LAW_LIMIT_MARGIN,
    TIME_LAW_REFINEMENTS,
)
from hyperjump.planner.plan import (
    Plan,
    PlanStatus,
    Segment,
    SegmentKind,
    SegmentPath,
    SmoothedSegment,
    Smoothing,
    SmoothStatus,
)
from hyperjump.planner.segments import SegmentBuilder
from hyperjump.planner.timing.interpolant import SplinePath
from hyperjump.planner.timing.timelaw import TimeLaw, rest_guess, timing_nlp
from hyperjump.problems import Problem


def _shifted(segment, start: float):
    """The segment with its times moved to begin at ``start`` (s), exactly."""
    t = segment.t - segment.t[0] + start
    t[0] = start
    transit = segment.transit
    if transit is not None:
        transit = (transit[0] - segment.t[0] + start, transit[1] - segment.t[0] + start)
    return dataclasses.replace(segment, t=t, transit=transit)


def smooth_plan(
    problem: Problem,
    plan_: Plan,
    progress: Callable[[str], None] | None = None,
    *,
    fallback: bool = False,
) -> Plan:
    """Smooth every velocity segment of a plan: at rest at both ends, the joint velocity and
    acceleration limits on the whole trajectory, the duration free.

    Each velocity segment keeps its path (``Segment.path``: velocity control's, so closure,
    eq. 45, the joint limits and the contact patches hold at every point of it, and its end
    configurations are exactly those velocity control found) and gets a time law from rest to
    rest (``planner.timing.timelaw``): the joint rates and accelerations within their limits
    (``Problem.joint_velocity_limits``, ``Problem.joint_acceleration_limits``), never faster
    than the goal's nominal speed, the duration at most ``smooth_max_stretch`` (T_planned +
    t_r) (t_r: the time the joints need to reach their planned rates at their acceleration
    limits), minimising T + w ∫ Σ_j (θ̈_j / a_j)² dt (w = ``smooth_effort_weight``). The
    time law's grid is the segment's own samples, each interval cut in equal parts so that
    there are at least ``smooth_nodes`` intervals: its grid points are the new samples (the
    old ones keep their diagnostics, being the same configurations). The law imposes the
    limits at its grid points and midpoints; where they are broken between them (checked at
    ``TIME_LAW_CHECK_POINTS`` points of every interval: the cubic spline of a sampled path
    rings after a corner of its samples), those intervals are cut and the law is solved
    again, at most ``TIME_LAW_REFINEMENTS`` times. A segment
    without a path (read from a file) is timed along the cubic spline of its samples
    (``planner.timing.interpolant.SplinePath``).

    Why a time law and not a new path: a Hermite-Simpson collocation of the whole segment
    (tried, and removed; in the git history) closes the chain between its nodes only to
    O(h⁴); with the ends at rest, 20 nodes left closure residuals of 3e-8 (baton, §3.5) and
    2e-6 (the ball's first segment) between nodes, and the baton needed 77 nodes (44 s) for
    1e-9. Velocity control's path closes everywhere, and its time law is an NLP of one
    variable per interior grid point.

    Jumps are at rest at both ends already (``planner.timing.rest_to_rest``): they are kept, moved
    in time as the segments before them change duration. ``planner.verify`` then checks the whole
    trajectory on a fine grid.

    A segment whose time law IPOPT does not find makes the plan infeasible, with IPOPT's
    status in the reason; it is never replaced by its unsmoothed samples unless ``fallback``
    is true, and then its record says it was kept.

    Parameters
    ----------
    problem
        The task (``problems.Problem``).
    plan_
        A plan of it (``planner.registry.plan``).
    progress
        Called with one line per velocity segment.
    fallback
        Keep a segment that cannot be smoothed as planned (the plan is then not at rest at
        its ends; ``Plan.smoothing`` says which).

    Returns
    -------
    Plan
        The smoothed plan, with ``smoothing`` filled in; infeasible when a segment could not
        be smoothed and ``fallback`` is false.
    """
    report = progress or (lambda message: None)
    started = time.perf_counter()
    settings = _TimeLawSettings.of(problem)
    builder = SegmentBuilder(problem)
    build_time = 0.0
    segments, records, failures = [], [], []
    clock = plan_.segments[0].t[0] if plan_.segments else 0.0
    for k, segment in enumerate(plan_.segments):
        if segment.kind is not SegmentKind.VELOCITY:
            segments.append(_shifted(segment, clock))
        else:
            timed = _time_velocity_segment(k, segment, clock, settings, builder, fallback)
            build_time += timed.build_time
            if timed.failure:
                failures.append(timed.failure)
            report(timed.line)
            segments.append(timed.segment)
            records.append(timed.record)
        clock = segments[-1].t[-1]
    smoothing = Smoothing(
        time_s=time.perf_counter() - started,
        build_time_s=build_time,
        effort_weight=settings.weight,
        fallback=fallback,
        segments=tuple(records),
    )
    smoothed = dataclasses.replace(plan_, segments=tuple(segments), smoothing=smoothing)
    if failures and not fallback and smoothed.status is PlanStatus.PLANNED:
        reason = "smoothing failed: " + "; ".join(failures)
        smoothed = dataclasses.replace(smoothed, status=PlanStatus.INFEASIBLE, reason=reason)
    return smoothed


@dataclass(frozen=True)
class _TimeLawSettings:
    """What every time law of a plan shares: the joints' indices in q (Σ n_i,), their
    velocity and acceleration limits (Σ n_i,) (m/s or rad/s, m/s² or rad/s²), the effort
    weight w, the fewest grid intervals and the duration's stretch (``smooth_max_stretch``)."""

    theta_index: np.ndarray
    v_max: np.ndarray
    a_max: np.ndarray
    weight: float
    fewest: int
    max_stretch: float

    @classmethod
    def of(cls, problem: Problem) -> _TimeLawSettings:
        """The settings of a task (``Problem.settings`` and its joint limits)."""
        settings = problem.settings
        return cls(
            theta_index=problem.system.theta_index,
            v_max=np.asarray(problem.joint_velocity_limits, dtype=float),
            a_max=np.asarray(problem.joint_acceleration_limits, dtype=float),
            weight=float(settings.smooth_effort_weight),
            fewest=int(settings.smooth_nodes),
            max_stretch=settings.smooth_max_stretch,
        )


@dataclass(frozen=True)
class _TimedSegment:
    """One velocity segment after ``_time_velocity_segment``: the segment to keep (timed, or
    as planned when its time law failed), its record, its progress line, the failure in words
    ("" when solved) and the time spent building the time law's NLP (s)."""

    segment: Segment
    record: SmoothedSegment
    line: str
    failure: str
    build_time: float


def _time_law_grid(knots: np.ndarray, fewest: int) -> tuple[np.ndarray, np.ndarray]:
    """The time law's grid: the path's knots (k,), each interval cut in equal parts so that
    there are at least ``fewest`` intervals.

    Returns the grid (K + 1,) and, for each grid point, the index of its knot (-1 between
    knots).
    """
    parts = max(1, math.ceil(fewest / (len(knots) - 1)))
    fractions = np.arange(parts) / parts
    grid = np.r_[(knots[:-1, None] + np.diff(knots)[:, None] * fractions).ravel(), knots[-1]]
    raw_index = np.full(grid.size, -1)
    raw_index[::parts] = np.arange(len(knots))
    return grid, raw_index


def _cruise_and_ramp(
    speed: float, d1: np.ndarray, settings: _TimeLawSettings
) -> tuple[float, float]:
    """The fastest ds/dt the path allows by the joint velocity limits (never above the goal's
    ``speed``) and the time (s) the joints need to reach it at their acceleration limits;
    d1 (P, Σ n_i) is dθ/ds at the time law's points."""
    peak = np.abs(d1).max(axis=0)
    moving = peak > 0
    cruise = min([speed, *(settings.v_max[moving] / peak[moving])])
    ramp = float(np.max(peak * cruise / settings.a_max, initial=0.0))
    return cruise, ramp


def _time_velocity_segment(
    k: int,
    segment: Segment,
    clock: float,
    settings: _TimeLawSettings,
    builder: SegmentBuilder,
    fallback: bool,
) -> _TimedSegment:
    """Time velocity segment ``k`` from rest to rest along its path, starting at ``clock``
    (s) (``smooth_plan``).

    The time law imposes the limits at its grid points and midpoints only; where the path's
    derivatives peak between them (a sampled path's spline rings after a corner of its
    samples), the law is checked at ``TIME_LAW_CHECK_POINTS`` points of every interval
    (``_peak_ratios``), every interval that breaks a limit there is cut (``_refined``) and
    the law solved again on the finer grid, at most ``TIME_LAW_REFINEMENTS`` times.
    """
    solve_started = time.perf_counter()
    path = segment.path or SplinePath.through(segment.t, segment.q)
    # the grid: the segment's own samples (their diagnostics stay valid: the same
    # configurations), each interval cut in equal parts so that there are at least
    # smooth_nodes intervals
    knots = np.asarray(path.knots, dtype=float)
    grid, raw_index = _time_law_grid(knots, settings.fewest)
    theta_index = settings.theta_index
    build_time, iterations, guess = 0.0, 0, None
    for refinement in range(TIME_LAW_REFINEMENTS + 1):
        intervals = grid.size - 1
        built = time.perf_counter()
        nlp = timing_nlp(intervals, theta_index.size)  # built once per process and size
        build_time += time.perf_counter() - built
        points = nlp.points(grid)
        q_points, d1_all, d2_all = path(points)
        d1, d2 = d1_all[:, theta_index], d2_all[:, theta_index]
        cruise, ramp = _cruise_and_ramp(path.speed, d1, settings)
        result = nlp.solve(
            grid,
            path.speed,
            d1,
            d2,
            settings.v_max,
            settings.a_max,
            settings.weight,
            settings.max_stretch * (segment.duration + ramp),
            rest_guess(grid, cruise, ramp) if guess is None else guess,
        )
        iterations += result.iterations
        if not result.success or refinement == TIME_LAW_REFINEMENTS:
            break
        peaks = _peak_ratios(path, result.law, settings)
        if np.all(peaks <= 1.0):
            break
        grid, raw_index = _refined(grid, raw_index, peaks)
        # start from the law so far: its ṡ² is linear in s on each interval
        guess = np.sqrt(np.interp(grid, result.law.s, result.law.rate**2))
    law = result.law
    record = SmoothedSegment(
        segment=k,
        status=SmoothStatus.SOLVED if result.success else SmoothStatus.FAILED,
        ipopt_status=result.ipopt_status,
        message="solved" if result.success else f"IPOPT: {result.ipopt_status}",
        iterations=iterations,
        nodes=intervals + 1,
        solve_time_s=time.perf_counter() - solve_started,
        duration_before_s=segment.duration,
        duration_after_s=law.duration if result.success else segment.duration,
        effort=result.effort if result.success else math.nan,
        kept=not result.success and fallback,
    )
    if not result.success:
        why = f"segment {k + 1}: smoothing failed (IPOPT: {result.ipopt_status})"
        line = why + (": kept as planned (--smooth-fallback)" if fallback else "")
        return _TimedSegment(_shifted(segment, clock), record, line, why, build_time)
    on_grid = slice(0, 2 * intervals + 1, 2)
    timed = _timed_samples(
        builder,
        segment,
        path,
        law,
        (q_points[on_grid], d1_all[on_grid], d2_all[on_grid]),
        clock,
        theta_index,
        knots,
        raw_index,
    )
    line = (
        f"segment {k + 1}: smoothed, at rest at both ends: {segment.duration:.3g} s -> "
        f"{law.duration:.3g} s ({iterations} IPOPT iterations, "
        f"{record.solve_time_s:.2f} s)"
    )
    return _TimedSegment(timed, record, line, "", build_time)


def _peak_ratios(path: SegmentPath, law: TimeLaw, settings: _TimeLawSettings) -> np.ndarray:
    """The largest ratio of a joint's rate or acceleration to its limit on each interval of
    ``law``'s grid (K,), checked at ``TIME_LAW_CHECK_POINTS`` + 1 points of the interval,
    uniform in s, both ends included (each with its own interval's s̈); above 1 where the
    law breaks a limit that ``planner.verify`` checks.
    """
    fractions = np.linspace(0.0, 1.0, TIME_LAW_CHECK_POINTS + 1)
    s = law.s[:-1, None] + np.diff(law.s)[:, None] * fractions  # (K, P)
    b = np.maximum(law.rate[:-1, None] ** 2 + 2 * law.accel[:, None] * (s - law.s[:-1, None]), 0)
    _, d1, d2 = path(s.ravel())
    d1 = d1[:, settings.theta_index].reshape(*s.shape, -1)
    d2 = d2[:, settings.theta_index].reshape(*s.shape, -1)
    velocity = np.abs(d1) * np.sqrt(b)[..., None] / settings.v_max
    acceleration = np.abs(d2 * b[..., None] + d1 * law.accel[:, None, None]) / settings.a_max
    return np.maximum(velocity, acceleration).max(axis=(1, 2))


def _refined(
    grid: np.ndarray, raw_index: np.ndarray, peaks: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The grid (K + 1,) and its knots' indices (``_time_law_grid``) with every interval
    whose peak ratio (``_peak_ratios``, (K,)) is above 1 cut in equal parts.

    The law holds the ratios at 1 - m (m = ``TIME_LAW_LIMIT_MARGIN``) where it imposes them,
    and between those points they rise by a second-order amount (the path's derivatives are
    smooth there, so the rise falls as the square of the points' spacing): an interval that
    peaks at r > 1 is cut in sqrt(2 (r - 1 + m) / m) parts (rounded up, at least 2, at most
    ``TIME_LAW_CHECK_POINTS``), so that the rise falls to m / 2, half the margin.
    """
    margin = TIME_LAW_LIMIT_MARGIN
    over = np.flatnonzero(peaks > 1.0)
    parts = np.ceil(np.sqrt(2 * (peaks[over] - 1.0 + margin) / margin)).astype(int)
    parts = np.clip(parts, 2, TIME_LAW_CHECK_POINTS)
    at = np.repeat(over + 1, parts - 1)
    fractions = np.concatenate([np.arange(1, p) / p for p in parts])
    cuts = grid[at - 1] + (grid[at] - grid[at - 1]) * fractions
    return np.insert(grid, at, cuts), np.insert(raw_index, at, -1)


def _timed_samples(
    builder: SegmentBuilder,
    segment: Segment,
    path: SegmentPath,
    law: TimeLaw,
    on_grid: tuple[np.ndarray, np.ndarray, np.ndarray],
    clock: float,
    theta_index: np.ndarray,
    knots: np.ndarray,
    raw_index: np.ndarray,
) -> Segment:
    """The velocity segment of the path's grid points timed by ``law`` from ``clock`` (s).

    ``on_grid`` is q, dq/ds and d²q/ds² at the grid points ((K + 1, n_q) each); the rates
    are q̇ = q' ṡ and q̈ = q'' ṡ² + q' s̈ (s̈ the acceleration with which each grid point is
    reached).
    """
    q, D1, D2 = on_grid
    rate = law.rate
    left = np.r_[law.accel[:1], law.accel]  # s̈ with which each grid point is reached
    q_dot = D1 * rate[:, None]
    q_ddot = D2 * (rate**2)[:, None] + D1 * left[:, None]
    s_progress = None
    if segment.progress is not None:
        s_progress = np.interp(law.s, knots, segment.progress)
    return builder.velocity(
        t=clock + law.t,
        q=q,
        q_dot=q_dot,
        theta_dot=q_dot[:, theta_index],
        theta_ddot=q_ddot[:, theta_index],
        event=segment.event,
        progress=s_progress,
        slowdown=segment.slowdown,
        rest_to_rest=True,
        path=path,
        time_law=law,
        same_as=(segment, raw_index),
    )
