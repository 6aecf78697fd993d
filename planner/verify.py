"""The last word on a plan: does every sample respect every limit of the task, and is the goal
reached? A plan is never reported planned when it does not.

What is checked, on the arrays a plan hands to its outputs (the CSV is written from them and
read back equal):

* every value finite; times increasing within a segment; each segment starts where the one
  before it ends (time and configuration);
* joint positions within their limits and joint rates within the task's velocity limits
  (recomputed from ``q`` and ``theta_dot``);
* the closure residual of the fingers in contact (recomputed) and the eq. 45 residual;
* the contact patches of the fingers in contact (recomputed), and the smallest margin of every
  generalized joint limit per sample (form closure and solidity included, as
  ``planner.segments`` evaluated it from the same arrays);
* the goal: the object's last pose is the goal's within ``GOAL_POSE_TOL``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hyperjump.models.limits import joint_margins, patch_margins
from hyperjump.models.motion import pose_error
from hyperjump.models.tolerances import (
    CLOSURE_TOL,
    GOAL_POSE_TOL,
    PLAN_MARGIN_TOL,
    ROLLING_TOL,
    VELOCITY_LIMIT_RTOL,
)
from hyperjump.planner.plan import Plan, PlanStatus, SegmentKind
from hyperjump.problems import Problem

#: At most this many violations are named in a reason (count).
SHOWN = 3


def violations(problem: Problem, plan: Plan) -> list[str]:
    """What in ``plan`` breaks a limit of ``problem`` or misses its goal (empty: nothing)."""
    system = problem.system
    found: list[str] = []
    limits = np.asarray(problem.joint_velocity_limits)
    previous = None
    for n, segment in enumerate(plan.segments, start=1):
        where = f"segment {n} ({segment.kind.value})"
        arrays = (segment.t, segment.q, segment.theta_dot, segment.T_PO, segment.min_margin)
        if not all(np.all(np.isfinite(a)) for a in arrays):
            found.append(f"{where}: a value that is not finite")
            continue
        if np.any(np.diff(segment.t) < 0) or (len(segment.t) > 1 and segment.t[-1] <= segment.t[0]):
            found.append(f"{where}: times do not increase")
        if previous is not None and (
            previous.t[-1] != segment.t[0] or not np.array_equal(previous.q[-1], segment.q[0])
        ):
            found.append(f"{where}: does not start where segment {n - 1} ends")
        previous = segment
        fast = np.abs(segment.theta_dot) - limits[None, :] * (1 + VELOCITY_LIMIT_RTOL)
        if np.any(fast > 0):
            k, j = np.unravel_index(int(np.argmax(fast)), fast.shape)
            found.append(
                f"{where}, t = {segment.t[k]:.6g} s: joint {_joint_name(problem, j)} moves at "
                f"{abs(segment.theta_dot[k, j]):.6g}, above its limit {limits[j]:.6g}"
            )
        contact = [i for i in range(system.m) if segment.in_contact[i]]
        for k, q in enumerate(segment.q):
            problems_here = _sample(problem, segment, k, q, contact)
            found += [f"{where}, t = {segment.t[k]:.6g} s: {p}" for p in problems_here]
            if len(found) > SHOWN:
                return found
        if segment.kind is SegmentKind.VELOCITY:
            rolling = float(segment.rolling_residual.max(initial=0.0))
            if rolling > ROLLING_TOL:
                found.append(f"{where}: eq. 45 residual {rolling:.3g} above {ROLLING_TOL:g}")
    if plan.status is PlanStatus.PLANNED:
        if not plan.segments:
            found.append("the plan has no segments")
        else:
            target = problem.goal.path(problem.T_PO0, problem.length_scale).T_end
            distance, angle = pose_error(target, plan.segments[-1].T_PO[-1])
            if max(distance, angle) > GOAL_POSE_TOL:
                found.append(
                    f"the goal is missed by {distance:.3g} m and {angle:.3g} rad "
                    f"(tolerance {GOAL_POSE_TOL:g})"
                )
    return found


def _joint_name(problem: Problem, j: int) -> str:
    return [joint.name for f in problem.system.fingers for joint in f.chain.joints][j]


def _sample(problem: Problem, segment, k: int, q: np.ndarray, contact: list[int]) -> list[str]:
    system = problem.system
    out = []
    for m in joint_margins(system, q):
        if m.value < -PLAN_MARGIN_TOL:
            out.append(f"{m.limit} crossed by {-m.value:.3g} {m.unit}")
    last = k == len(segment.q) - 1
    touching = list(range(system.m)) if segment.kind is SegmentKind.VELOCITY or last else contact
    patches = patch_margins(system, q, problem.fingertip_patches, problem.object_patch)
    for m in patches:
        if m.limit.finger in touching and m.value < -PLAN_MARGIN_TOL:
            out.append(f"{m.limit} crossed by {-m.value:.3g}")
    if segment.min_margin[k] < -PLAN_MARGIN_TOL:
        out.append(f"{segment.min_margin_where[k]} crossed by {-segment.min_margin[k]:.3g}")
    if len(touching) == system.m:
        residual = float(np.abs(system.closure_compiled(q)[0]).max(initial=0.0))
    else:
        held = problem.holding_subsystem(touching)
        T_vec = np.asarray(segment.T_PO[k]).ravel(order="F")
        residual = float(np.abs(held.pose_compiled(system.restrict(q, touching), T_vec)[0]).max())
    if residual > CLOSURE_TOL:
        out.append(f"closure residual {residual:.3g} above {CLOSURE_TOL:g}")
    return out


def verify(problem: Problem, plan: Plan) -> Plan:
    """``plan``, or, when it breaks a limit or misses the goal (``violations``) while it says
    planned, the same segments marked infeasible with what is wrong."""
    if plan.status is not PlanStatus.PLANNED:
        return plan
    found = violations(problem, plan)
    if not found:
        return plan
    more = f" (and {len(found) - SHOWN} more)" if len(found) > SHOWN else ""
    reason = "the plan breaks the task's limits: " + "; ".join(found[:SHOWN]) + more
    return dataclasses.replace(plan, status=PlanStatus.INFEASIBLE, reason=reason)
