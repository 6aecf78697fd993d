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
* the goal: the object's last pose is the goal's within ``GOAL_POSE_TOL``;
* every segment that claims to go from rest to rest (``Segment.rest_to_rest``: jumps,
  smoothed velocity segments) does so, and its trajectory between the samples
  (``planner.timing.interpolant``) keeps, on a fine grid (``FINE_SAMPLES`` instants per interval,
  both one-sided ends of each, where the accelerations jump), the joint limits, the joint
  velocity and acceleration limits, the contact patches of the fingers in contact and, for
  a velocity segment, closure (``CLOSURE_TOL``) and eq. 45 (``ROLLING_TOL``). The other
  generalized joint limits (form closure, solidity) are checked on the samples.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hyperjump.models.limits import joint_margin_values, joint_margins, patch_margins
from hyperjump.models.motion import pose_error
from hyperjump.models.tolerances import (
    ACCELERATION_LIMIT_RTOL,
    CLOSURE_TOL,
    GOAL_POSE_TOL,
    PLAN_MARGIN_TOL,
    ROLLING_TOL,
    VELOCITY_LIMIT_RTOL,
)
from hyperjump.planner.plan import Plan, PlanStatus, Segment, SegmentKind
from hyperjump.planner.timing.interpolant import fine_states
from hyperjump.problems import Problem

#: At most this many violations are named in a reason (count).
SHOWN = 3

#: Instants per interval between samples at which a rest-to-rest segment's trajectory is
#: checked, besides both ends of the interval (count).
FINE_SAMPLES = 4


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
        if segment.rest_to_rest:
            found += [f"{where}: {p}" for p in trajectory_violations(problem, segment)]
            if len(found) > SHOWN:
                return found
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


def trajectory_violations(problem: Problem, segment: Segment) -> list[str]:
    """What a rest-to-rest segment breaks between (and at) its samples (module docstring):
    at most one line per kind of limit, at its worst instant."""
    system = problem.system
    theta = system.theta_index
    out: list[str] = []
    ends = segment.theta_dot[[0, -1]]
    if np.any(ends != 0):
        out.append(f"the joints are not at rest at its ends (|θ̇| up to {np.abs(ends).max():.3g})")
    if segment.q_dot is not None and np.any(segment.q_dot[[0, -1]] != 0):
        out.append("the contact coordinates are not at rest at its ends")
    released = segment.released if segment.kind is SegmentKind.JUMP else None
    try:
        times, q, q_dot, q_ddot = fine_states(
            segment, FINE_SAMPLES, None if released is None else system.phi_slice(released)
        )
    except ValueError as error:
        return [*out, f"its trajectory cannot be checked: {error}"]
    times = times.ravel()
    q, q_dot, q_ddot = (a.reshape(-1, system.n_q) for a in (q, q_dot, q_ddot))
    joints = [j.name for f in system.fingers for j in f.chain.joints]
    margins, labels = joint_margin_values(system, q)
    bounded = [limit.where for limit, _ in labels]
    _worst(out, times, -margins, PLAN_MARGIN_TOL, "beyond its joint limit", bounded)
    v_max = np.asarray(problem.joint_velocity_limits, dtype=float)
    a_max = np.asarray(problem.joint_acceleration_limits, dtype=float)
    fast = np.abs(q_dot[:, theta]) - v_max * (1 + VELOCITY_LIMIT_RTOL)
    _worst(out, times, fast, 0.0, "above its velocity limit", joints)
    if segment.time_law is None and segment.theta_ddot is not None:
        # a timed jump's acceleration is constant between samples, each interval's the left
        # limit at its end: the samples hold every value it takes (and differences of
        # samples microseconds apart would not)
        when, accelerations = segment.t, np.asarray(segment.theta_ddot)
    else:
        when, accelerations = times, q_ddot[:, theta]
    hard = np.abs(accelerations) - a_max * (1 + ACCELERATION_LIMIT_RTOL)
    _worst(out, when, hard, 0.0, "above its acceleration limit", joints)
    touching = [i for i in range(system.m) if segment.in_contact[i]]
    obj = system.object_surface
    object_patch = problem.object_patch or (obj.u_range, obj.v_range)
    for i in touching:
        finger = system.fingers[i]
        phi = q[:, system.phi_slice(i)]
        tip = problem.fingertip_patches.get(finger.name, (finger.tip.u_range, finger.tip.v_range))
        for name, coords, ((u0, u1), (v0, v1)) in (
            ("object_patch", phi[:, 0:2], object_patch),
            ("fingertip_patch", phi[:, 2:4], tip),
        ):
            cross = np.max(
                [u0 - coords[:, 0], coords[:, 0] - u1, v0 - coords[:, 1], coords[:, 1] - v1],
                axis=0,
            )
            k = int(np.argmax(cross))
            if cross[k] > PLAN_MARGIN_TOL:
                out.append(
                    f"t = {times[k]:.6g} s: {name}:{finger.name} crossed by {cross[k]:.3g} "
                    "between samples"
                )
    if segment.kind is SegmentKind.VELOCITY:
        closure = np.array([np.abs(system.closure_compiled(x)[0]).max(initial=0.0) for x in q])
        rolling = np.array(
            [
                np.abs(system.physical_compiled(x, v)[0]).max(initial=0.0)
                for x, v in zip(q, q_dot, strict=True)
            ]
        )
        for label, values, tol in (
            ("closure residual", closure, CLOSURE_TOL),
            ("eq. 45 residual", rolling, ROLLING_TOL),
        ):
            k = int(np.argmax(values))
            if values[k] > tol:
                out.append(f"t = {times[k]:.6g} s: {label} {values[k]:.3g} above {tol:g}")
    return out


def _worst(out: list[str], times, excess: np.ndarray, tol: float, what: str, joints) -> None:
    """Name the worst of ``excess`` (instants x joints, the joints' names ``joints``) when it
    is above ``tol``."""
    if not excess.size:
        return
    k, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    if excess[k, j] > tol:
        out.append(f"t = {times[k]:.6g} s: joint {joints[j]} {what} by {excess[k, j]:.3g}")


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
