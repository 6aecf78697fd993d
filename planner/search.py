"""The mode sequence (paper §3.4-3.5): velocity segments and hyperspace jumps to the goal.

``plan(problem)`` checks the start, then alternates:

* a **velocity segment** (``planner.velocity.integrate``): all fingers in contact, the object
  turned at the goal's rate, until the goal or the first generalized-joint-limit event
  (contact patches, joint limits, form closure);
* a **hyperspace jump** (``planner.jumps``): release a finger (the one whose limit ended the
  segment first, when the others can hold the object), re-engage it where the next segments
  have the most room, and plan its transit.

When the goal is reached with a contact on the edge of its patch, one more jump leaves the
hand ready to continue (the paper's f -> a', "in a position to continue repeating this
procedure indefinitely"). When no finger can be released, or no re-engagement or transit is
found, the plan ends infeasible with the reason and how far the object got.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable

import numpy as np

from hyperjump.models import se3
from hyperjump.models.limits import LimitEvaluator
from hyperjump.models.tolerances import CLOSURE_TOL, EDGE_TOL, GOAL_TOL
from hyperjump.planner import jumps
from hyperjump.planner.manifold import seed_ompl
from hyperjump.planner.plan import Plan, PlanStatus, Segment, SegmentKind
from hyperjump.planner.velocity import Limit, Status, integrate, patch_limits, rotation_twist
from hyperjump.problems import Problem
from hyperjump.problems.problem import RotateGoal

log = logging.getLogger(__name__)

#: Samples of a velocity segment (count): this many per radian of the goal still to go,
#: counted up to half a turn, spread over the motion to its event; at least ``MIN_SAMPLES``.
SAMPLES_PER_RAD = 30
MIN_SAMPLES = 8
#: Fractions of a velocity segment to back off to when no finger can jump at its end.
BACK_OFF = (0.75, 0.5, 0.25)
#: Most segments a plan may have (count): a guard against a search that makes no progress.
MAX_SEGMENTS = 400


class _Infeasible(Exception):
    """Internal: the search cannot go on (the message is the reason)."""


class _NoRoom(Exception):
    """Internal: a velocity segment cannot start: the limit named by the message is on its
    boundary and the motion would cross it at once."""


def plan(
    problem: Problem,
    *,
    seed: int | None = None,
    time_limit: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> Plan:
    """Plan velocity segments and hyperspace jumps that turn the object to the goal.

    Parameters
    ----------
    problem
        The task (``problems.load``); its goal must be a ``RotateGoal``.
    seed
        OMPL's seed (default the task's); OMPL seeds once per process.
    time_limit
        Planning time allowed (s), default the task's.
    progress
        Called with a one-line message after every segment.

    Returns
    -------
    Plan
        ``PlanStatus.PLANNED``, or ``INFEASIBLE`` with the reason (the segments found so far
        are kept).
    """
    started = time.perf_counter()
    seed = problem.seed if seed is None else int(seed)
    limit = problem.time_limit if time_limit is None else float(time_limit)
    from hyperjump.planner import within_mode

    if within_mode.applies(problem):  # a parallel mechanism: search its closure manifold
        return within_mode.plan_within_mode(problem, seed=seed, time_limit=limit, progress=progress)
    seed_ompl(seed)
    system = problem.system
    names = tuple(f.name for f in system.fingers)
    joints = tuple(tuple(j.name for j in f.chain.joints) for f in system.fingers)
    segments: list[Segment] = []
    angle = 0.0

    def finish(status: PlanStatus, reason: str) -> Plan:
        signed = math.copysign(angle, goal.angle) if isinstance(goal, RotateGoal) else 0.0
        elapsed = time.perf_counter() - started
        return Plan(status, reason, names, joints, tuple(segments), seed, elapsed, signed)

    goal = problem.goal
    if not isinstance(goal, RotateGoal):
        return finish(PlanStatus.INFEASIBLE, "only rotation goals are planned so far")
    search = _Search(problem, progress or (lambda message: None))
    search.deadline = started + limit
    try:
        search.check_start()
        q, t = np.array(problem.q0), 0.0
        total = abs(goal.angle)
        while True:
            if time.perf_counter() - started > limit:
                raise _Infeasible(f"time limit of {limit:g} s reached")
            if len(segments) >= MAX_SEGMENTS:
                raise _Infeasible(f"more than {MAX_SEGMENTS} segments")
            try:
                segment, turned = search.velocity_segment(q, t, total - angle)
            except _NoRoom as blocked:
                # a contact on its edge at the start of a segment: jump first (once)
                if segments and segments[-1].kind is SegmentKind.JUMP:
                    raise _Infeasible(f"no room to move: {blocked} is on its boundary") from None
                jump = search.jump(q, t, str(blocked), total - angle)
                segments.append(jump)
                q, t = jump.q[-1], float(jump.t[-1])
                search.report(f"segment {len(segments)}: jump of {jump.released} (no room)")
                continue
            segments.append(segment)
            angle += turned
            q, t = segment.q[-1], float(segment.t[-1])
            search.report(
                f"segment {len(segments)}: velocity, turned {math.degrees(angle):.2f} "
                f"deg, ended by {segment.event}"
            )
            done = angle >= total - GOAL_TOL
            if done and not search.on_edge(q):
                break
            try:
                jump = search.jump(q, t, segment.event, total - angle if not done else total)
            except _Infeasible as no_jump:
                if done or time.perf_counter() > search.deadline:
                    raise
                # back off: end the segment earlier, where a jump may still be possible
                jump, shorter, kept = search.back_off(segment, total - angle + turned, no_jump)
                segments[-1] = shorter
                angle += kept - turned
            segments.append(jump)
            q, t = jump.q[-1], float(jump.t[-1])
            search.report(f"segment {len(segments)}: jump of {jump.released}")
            if done:
                break
    except _Infeasible as stop:
        return finish(PlanStatus.INFEASIBLE, f"{stop}; the object turned by {angle:.6g} rad")
    return finish(PlanStatus.PLANNED, "")


class _Search:
    """The state the search shares between segments (compiled evaluators, scene, twist)."""

    def __init__(self, problem: Problem, report: Callable[[str], None]) -> None:
        self.problem = problem
        self.report = report
        self.deadline = math.inf  # perf_counter() time by which the plan must be done
        system = problem.system
        goal = problem.goal
        self.rate = goal.rate
        self.twist = rotation_twist(
            np.asarray(problem.T_PO0), goal.axis, goal.rate * np.sign(goal.angle)
        )
        self.limits = LimitEvaluator(
            system,
            problem.mu,
            problem.torsional_mu,
            problem.characteristic_length,
            problem.fingertip_patches,
            problem.object_patch,
        )
        self.scene = problem.collision_scene()
        self.events = [
            *patch_limits(system, problem.fingertip_patches, problem.object_patch),
            *self._joint_limits(),
            Limit("form_closure", self._closure_margin),
        ]

    # ---------------------------------------------------------------- checks
    def _joint_limits(self) -> list[Limit]:
        system = self.problem.system
        limits = []
        for i, finger in enumerate(system.fingers):
            s = system.theta_slice(i)
            for j, joint in enumerate(finger.chain.joints):
                if math.isinf(joint.lower) and math.isinf(joint.upper):
                    continue
                k = s.start + j
                limits.append(
                    Limit(
                        f"joint:{joint.name}",
                        lambda q, k=k, lo=joint.lower, hi=joint.upper: min(q[k] - lo, hi - q[k]),
                    )
                )
        return limits

    def _closure_margin(self, q: np.ndarray) -> float:
        return next(m for m in self.limits(q).margins if m.kind == "form_closure").value

    def check_start(self) -> None:
        system, q0 = self.problem.system, np.asarray(self.problem.q0)
        residual = float(np.abs(system.closure_compiled(q0)[0]).max(initial=0.0))
        if residual > CLOSURE_TOL:
            raise _Infeasible(f"the start does not close the chain (residual {residual:.3g})")
        self.problem.pose_scene(self.scene, q0)
        report = self.limits(q0, self.scene)
        if not report.ok:
            m = report.tightest
            raise _Infeasible(f"the start crosses the limit {m.kind}:{m.where} ({m.value:.3g})")
        rank = system.kinematic_determination(q0)
        if not rank.determined:
            raise _Infeasible(
                f"the contact velocities at the start are kinematically underdetermined "
                f"(eq. 45 rank {rank.rank} of {rank.n_contact_velocities})"
            )

    def on_edge(self, q: np.ndarray) -> bool:
        """True when a contact sits on the edge of its patch (no room to go on)."""
        return any(limit.margin(q) <= EDGE_TOL for limit in self.events[:-1])

    # ---------------------------------------------------------------- segments
    def velocity_segment(self, q: np.ndarray, t0: float, remaining: float) -> tuple[Segment, float]:
        system = self.problem.system
        duration = remaining / self.rate
        # samples over the motion to its event: as many as for half a turn at most
        samples = max(MIN_SAMPLES, math.ceil(SAMPLES_PER_RAD * min(remaining, math.pi)))
        traj = integrate(
            system,
            q,
            self.twist,
            duration * (1 + 1e-9),
            limits=self.events,
            goal_angle=remaining,
            samples=samples,
        )
        if traj.status in (Status.NOT_ACHIEVABLE, Status.SOLVER_FAILED, Status.LIMIT_AT_START):
            raise _Infeasible(f"velocity control stopped: {traj.status.value}: {traj.message}")
        if traj.t_end <= 0:
            raise _NoRoom(traj.event or "")
        reached = float(traj.rotation_angle[-1]) >= remaining - GOAL_TOL
        goal = reached or traj.status in (Status.GOAL_ANGLE, Status.TIME)
        event = "goal" if goal else (traj.event or "")
        rolling = np.array(
            [
                np.abs(system.physical_compiled(qk, qd)[0]).max(initial=0.0)
                for qk, qd in zip(traj.q, traj.q_dot, strict=True)
            ]
        )
        margins, where = self._margins(traj.q)
        segment = Segment(
            SegmentKind.VELOCITY,
            t0 + traj.t,
            traj.q,
            traj.theta_dot,
            traj.T_PO,
            np.ones(system.m, dtype=bool),
            traj.closure_after,
            rolling,
            margins,
            where,
            None,
            event,
        )
        return segment, float(traj.rotation_angle[-1])

    def _margins(
        self, qs: np.ndarray, free: int | None = None
    ) -> tuple[np.ndarray, tuple[str, ...]]:
        values, where = [], []
        for qk in qs:
            margins = [
                m
                for m in self.limits(qk).margins
                if free is None
                or (
                    m.kind != "form_closure"
                    and not m.where.startswith(self.problem.system.fingers[free].name)
                )
            ]
            tight = min(margins, key=lambda m: m.value)
            values.append(tight.value)
            where.append(f"{tight.kind}:{tight.where}")
        return np.array(values), tuple(where)

    def back_off(
        self, segment: Segment, remaining: float, failure: _Infeasible
    ) -> tuple[Segment, Segment, float]:
        """Shorten a velocity segment to ``BACK_OFF`` fractions of its samples until a jump
        is possible at its new end. Returns (the jump, the shortened segment, the rotation it
        makes (rad)); raises ``failure`` (with a note) when no fraction works."""
        k_end = len(segment.t) - 1
        for fraction in BACK_OFF:
            k = max(round(fraction * k_end), 1)
            try:
                jump = self.jump(segment.q[k], float(segment.t[k]), segment.event, remaining)
            except _Infeasible:
                continue
            cut = slice(0, k + 1)
            shorter = dataclasses.replace(
                segment,
                t=segment.t[cut],
                q=segment.q[cut],
                theta_dot=segment.theta_dot[cut],
                T_PO=segment.T_PO[cut],
                closure_residual=segment.closure_residual[cut],
                rolling_residual=segment.rolling_residual[cut],
                min_margin=segment.min_margin[cut],
                min_margin_where=segment.min_margin_where[cut],
                event=f"back-off before {segment.event}",
            )
            R = segment.T_PO[0][:3, :3].T @ segment.T_PO[k][:3, :3]
            turned = float(np.linalg.norm(se3.log(se3.transform(R, np.zeros(3)))[3:]))
            self.report(f"backed off to {fraction:.0%} of the segment to jump")
            return jump, shorter, turned
        raise _Infeasible(f"{failure} (also after shortening the segment)") from None

    def jump(self, q: np.ndarray, t0: float, event: str, remaining: float) -> Segment:
        problem, system = self.problem, self.problem.system
        horizon = min(remaining, math.pi) / self.rate
        reasons = []
        T_PO = np.asarray(system.object_pose(q))
        if event == "goal":  # the goal and a limit met: the tightest limit says who jumps
            event = min(self.events[:-1], key=lambda limit: limit.margin(q)).name
        for release in jumps.release_order(event, system):
            if time.perf_counter() > self.deadline:
                raise _Infeasible("time limit reached during a jump")
            name = system.fingers[release].name
            holding = jumps.holding_check(problem, q, release)
            if not holding.ok:
                reasons.append(f"{name}: {holding.reason}")
                continue
            found = jumps.reengage(
                problem, q, release, self.twist, horizon, self.scene, self.limits, self.deadline
            )
            if found is None:
                reasons.append(f"{name}: no valid re-engagement")
                continue
            path = jumps.transit(problem, q, found.q, release, T_PO, self.scene, self.deadline)
            if path is None:
                reasons.append(f"{name}: no collision-free transit")
                continue
            return self._jump_segment(q, found.q, path, release, t0, T_PO)
        raise _Infeasible("no finger can jump: " + "; ".join(reasons))

    def _jump_segment(
        self,
        q: np.ndarray,
        q_new: np.ndarray,
        path: np.ndarray,
        release: int,
        t0: float,
        T_PO: np.ndarray,
    ) -> Segment:
        problem, system = self.problem, self.problem.system
        s_theta = system.theta_slice(release)
        times = jumps.timed(path, _finger_velocity_limits(problem, release))
        k = len(times)
        qs = np.repeat(q[None, :], k, axis=0)
        qs[:, s_theta] = path
        qs[-1] = q_new  # re-engaged: its new contact coordinates
        theta_dot = np.zeros((k, sum(f.n_joints for f in system.fingers)))
        rates = np.gradient(path, times, axis=0) if k > 1 else np.zeros_like(path)
        start = sum(f.n_joints for f in system.fingers[:release])
        theta_dot[:, start : start + path.shape[1]] = rates
        theta_dot[0] = theta_dot[-1] = 0.0
        keep = [i for i in range(system.m) if i != release]
        held = jumps.held_subsystem(
            system, tuple(keep), tuple(system.contact_types[i] for i in keep)
        )
        T_vec = T_PO.ravel(order="F")
        closure = np.array(
            [np.abs(held.pose_compiled(system.restrict(qk, keep), T_vec)[0]).max() for qk in qs]
        )
        in_contact = np.ones(system.m, dtype=bool)
        in_contact[release] = False
        margins, where = self._margins(qs[:-1], free=release)
        end_margins, end_where = self._margins(qs[-1:])
        return Segment(
            SegmentKind.JUMP,
            t0 + times,
            qs,
            theta_dot,
            np.repeat(T_PO[None], k, axis=0),
            in_contact,
            closure,
            np.zeros(k),
            np.r_[margins, end_margins],
            (*where, *end_where),
            system.fingers[release].name,
            "",
        )


def _finger_velocity_limits(problem: Problem, release: int) -> np.ndarray:
    system = problem.system
    start = sum(f.n_joints for f in system.fingers[:release])
    n = system.fingers[release].n_joints
    return np.asarray(problem.joint_velocity_limits)[start : start + n]


#: Collocation nodes per smoothed velocity segment (count).
SMOOTH_NODES = 20


def smooth_plan(
    problem: Problem, plan_: Plan, progress: Callable[[str], None] | None = None
) -> Plan:
    """Hand every velocity segment of a plan to the CasADi smoother (``planner.smooth``).

    Each segment keeps its start and end configurations and its duration; the object's rate
    is free in between, the joint, joint-velocity and fingertip-patch limits are bounds, and
    the objective is the integrated squared joint acceleration. A segment the smoother cannot
    solve is kept as planned and reported through ``progress`` with IPOPT's status, never
    replaced by the initial guess silently. Jumps are kept as they are.
    """
    from hyperjump.planner.smooth import SegmentLimits, smooth_segment

    report = progress or (lambda message: None)
    system = problem.system
    search = _Search(problem, report)
    limits = SegmentLimits(
        joint_velocity=np.asarray(problem.joint_velocity_limits),
        fingertip_patches=dict(problem.fingertip_patches),
    )
    started = time.perf_counter()
    segments = []
    for k, segment in enumerate(plan_.segments):
        if segment.kind is not SegmentKind.VELOCITY:
            segments.append(segment)
            continue
        result = smooth_segment(system, segment.t, segment.q, n_nodes=SMOOTH_NODES, limits=limits)
        if not result.success:
            report(f"segment {k + 1}: smoothing failed ({result.ipopt_status}): kept as planned")
            segments.append(segment)
            continue
        q = result.q
        T_PO = np.array([system.extended_compiled(qk)[0][:, :4] for qk in q])
        closure = np.array([np.abs(system.closure_compiled(qk)[0]).max(initial=0.0) for qk in q])
        rolling = np.array(
            [
                np.abs(system.physical_compiled(qk, qd)[0]).max(initial=0.0)
                for qk, qd in zip(q, result.qdot, strict=True)
            ]
        )
        margins, where = search._margins(q)
        segments.append(
            Segment(
                SegmentKind.VELOCITY,
                result.times,
                q,
                result.theta_dot,
                T_PO,
                segment.in_contact,
                closure,
                rolling,
                margins,
                where,
                None,
                segment.event,
            )
        )
        report(f"segment {k + 1}: smoothed, ∫|θ̈|² = {result.cost:.3g}")
    elapsed = time.perf_counter() - started
    return Plan(
        plan_.status,
        plan_.reason,
        plan_.finger_names,
        plan_.joint_names,
        tuple(segments),
        plan_.seed,
        plan_.planning_time_s + elapsed,
        plan_.object_angle,
    )
