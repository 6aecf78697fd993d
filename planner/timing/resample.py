"""A plan resampled at a uniform rate, for a controller (``hyperjump plan --sample-rate HZ``).

The instants are t_k = t_0 + k / rate for k = 0, 1, …, up to the plan's end (and one more
instant past it when the plan ends at rest, where the trajectory holds its last
configuration); each instant belongs to the segment whose [start, end) holds it. The values
are the trajectory's own (``planner.timing.interpolant.segment_states``: a smoothed segment's path
and time law, a jump's exact profile), never a linear interpolation of the samples; every
row's diagnostics (closure and eq. 45 residuals, the tightest limit) are computed again by
``planner.segments.SegmentBuilder``.

A resampled plan is for writing: its segments do not include their end instants, so the
configurations between segments (a, b, … of the baton) are not rows; every segment must last
at least one sampling period (a shorter one would have no row).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from hyperjump.models.bounds import MAX_RESAMPLED_ROWS
from hyperjump.models.tolerances import SAMPLE_COUNT_TOL
from hyperjump.planner.plan import Plan, Segment, SegmentKind
from hyperjump.planner.timing.interpolant import segment_states
from hyperjump.problems import Problem


class ResampleError(ValueError):
    """A plan that cannot be resampled at the rate asked for (the message says why)."""


def uniform_times(t_start: float, t_end: float, rate: float, past_end: bool) -> np.ndarray:
    """t_start + k / rate for k = 0 … K, K the last with t_k <= t_end (to a rounding of
    ``SAMPLE_COUNT_TOL`` periods), and K + 1 too when ``past_end`` and t_K < t_end."""
    if not (math.isfinite(rate) and rate > 0):
        raise ResampleError(f"rate: expected a positive number of samples per second, got {rate}")
    span = (t_end - t_start) * rate
    count = math.floor(span + SAMPLE_COUNT_TOL)
    if past_end and count < span - SAMPLE_COUNT_TOL:
        count += 1
    if count + 1 > MAX_RESAMPLED_ROWS:
        raise ResampleError(
            f"rate: {rate:g} Hz over {t_end - t_start:.6g} s would be {count + 1} rows, more "
            f"than {MAX_RESAMPLED_ROWS}"
        )
    return t_start + np.arange(count + 1) / rate


def resample(problem: Problem, plan: Plan, rate: float) -> Plan:
    """``plan`` at ``rate`` samples per second (module docstring).

    Raises
    ------
    ResampleError
        A segment shorter than the period, or a segment whose trajectory is not known
        (a plan read from a CSV).
    """
    from hyperjump.planner.segments import SegmentBuilder

    if not plan.segments:
        return plan
    last = plan.segments[-1]
    at_rest = bool(np.all(last.theta_dot[-1] == 0)) and (
        last.q_dot is None or bool(np.all(last.q_dot[-1] == 0))
    )
    times = uniform_times(float(plan.segments[0].t[0]), float(last.t[-1]), rate, at_rest)
    starts = np.array([s.t[0] for s in plan.segments])
    owner = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
    builder = SegmentBuilder(problem)
    segments = []
    for n, segment in enumerate(plan.segments):
        mine = times[owner == n]
        if mine.size == 0:
            period = 1.0 / rate  # inf for a rate below 1 / the largest float
            every = f"{period:.3g} s" if math.isfinite(period) else "beyond any float"
            raise ResampleError(
                f"segment {n + 1} ({segment.kind.value}) lasts {segment.duration:.3g} s, less "
                f"than the sampling period {every}: it would have no sample"
            )
        try:
            segments.append(_resampled(builder, problem, segment, mine))
        except ValueError as error:
            raise ResampleError(f"segment {n + 1}: {error}") from None
    return dataclasses.replace(plan, segments=tuple(segments))


def _resampled(builder, problem: Problem, segment: Segment, times: np.ndarray) -> Segment:
    system = problem.system
    theta = system.theta_index
    inside = np.minimum(times, segment.t[-1])
    released = segment.released if segment.kind is SegmentKind.JUMP else None
    q, q_dot, q_ddot = segment_states(
        segment, inside, None if released is None else system.phi_slice(released)
    )
    beyond = times > segment.t[-1]  # past the plan's end, which is at rest: held
    q_dot[beyond] = 0.0
    q_ddot[beyond] = 0.0
    progress = None
    if segment.progress is not None:
        progress = np.interp(inside, segment.t, segment.progress)
    if segment.kind is SegmentKind.VELOCITY:
        return builder.velocity(
            t=times,
            q=q,
            q_dot=q_dot,
            theta_dot=q_dot[:, theta],
            theta_ddot=q_ddot[:, theta],
            event=segment.event,
            progress=progress,
            slowdown=segment.slowdown,
        )
    lift, approach = segment.transit or (segment.t[0], segment.t[-1])
    first = int(np.searchsorted(times, lift, side="left"))
    last = int(np.searchsorted(times, approach, side="right")) - 1
    return builder.jump(
        t=times,
        q=q,
        theta_dot=q_dot[:, theta],
        theta_ddot=q_ddot[:, theta],
        release=released,
        T_PO=segment.T_PO[0],
        transit=(first, max(last, first - 1)),
        progress=None if progress is None else float(progress[0]),
        reengaged=bool(inside[-1] >= segment.t[-1]),
    )
