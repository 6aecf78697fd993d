"""Planning within one mode when the contacts do not roll (paper §3.2, §3.4).

With adhesive or rigid conforming contacts every contact coordinate φ_i stays where it is
(ṽ_ci = 0, eq. 43), and the fingers and the object form a parallel mechanism: its
configurations are the joint values θ that close the chain with φ fixed (eq. 35). Moving the
object to a goal pose around obstacles is a search on that manifold, not velocity control:

* the constraint is the closure residual of θ at the fixed φ, reduced to independent rows
  (a pivoted QR of its Jacobian at the start: a Cartesian hand with fixed fingertip
  orientations, for instance, leaves its rotational rows dependent);
* the goal configuration comes from each finger's inverse kinematics onto the goal pose;
* OMPL's RRTConnect on the Projected constrained space connects them, with the joint limits
  as bounds and FCL (object, fingers, the task's obstacles) as validity; every state of the
  interpolated path is checked again (OMPL's motion checks on projected spaces can miss).
"""

from __future__ import annotations

import itertools
import logging
import time
from collections.abc import Callable

import casadi as ca
import numpy as np
import scipy.linalg
from ompl import base as ob
from ompl import geometric as og

from hyperjump.models import se3
from hyperjump.models.compiled import compile_function
from hyperjump.models.contact import contact_transform
from hyperjump.models.contact_types import ContactType
from hyperjump.models.limits import LimitEvaluator
from hyperjump.models.tolerances import CLOSURE_TOL, PROJECTION_TOL, RANK_RTOL
from hyperjump.planner import jumps
from hyperjump.planner.manifold import PROJECTION_ITERATIONS, KernelConstraint, seed_ompl
from hyperjump.planner.plan import Plan, PlanStatus, Segment, SegmentKind
from hyperjump.problems import Problem
from hyperjump.problems.problem import PoseGoal

log = logging.getLogger(__name__)

#: Contact types that keep every contact coordinate fixed (no rolling, no sliding).
FIXED_CONTACTS = (ContactType.ADHESIVE, ContactType.RIGID_CONFORMING)
#: The longest step between checked (and returned) path states, as a fraction of the joint
#: space's extent.
MAX_STEP_FRACTION = 0.005


class _StraightProjectedMotion(ob.MotionValidator):
    """A motion is valid when every point of the straight piece in θ between its ends,
    projected onto the manifold, is valid (``check``): the same curve the returned path
    follows, so that what OMPL accepted is what is written."""

    def __init__(self, info: ob.SpaceInformation, check: Callable) -> None:
        super().__init__(info)
        self._check = check

    def checkMotion(self, s1, s2, *last) -> bool:
        n = self._check.n
        return bool(
            self._check(np.array([s1[k] for k in range(n)]), np.array([s2[k] for k in range(n)]))
            is not None
        )


def applies(problem: Problem) -> bool:
    """True when the task is a parallel mechanism with a pose goal (this module plans it)."""
    fixed = all(c in FIXED_CONTACTS for c in problem.system.contact_types)
    return fixed and isinstance(problem.goal, PoseGoal)


def plan_within_mode(
    problem: Problem,
    *,
    seed: int | None = None,
    time_limit: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> Plan:
    """Move the object to the goal pose with the contacts fixed, around the obstacles."""
    started = time.perf_counter()
    report = progress or (lambda message: None)
    seed = problem.seed if seed is None else int(seed)
    limit = problem.time_limit if time_limit is None else float(time_limit)
    seed_ompl(seed)
    system = problem.system
    names = tuple(f.name for f in system.fingers)
    joints = tuple(tuple(j.name for j in f.chain.joints) for f in system.fingers)
    q0 = np.array(problem.q0)
    theta_index = system.theta_index

    def finish(status: PlanStatus, reason: str, segments: tuple[Segment, ...] = ()) -> Plan:
        return Plan(
            status, reason, names, joints, segments, seed, time.perf_counter() - started, 0.0
        )

    # the closure residual of θ with φ fixed, on independent rows
    theta = ca.SX.sym("theta", theta_index.size)
    q = ca.SX(ca.DM(q0))
    for k, index in enumerate(theta_index):
        q[int(index)] = theta[k]
    residual = system.closure_residual(q)
    full = ca.Function("closure_theta", [theta], [residual, ca.jacobian(residual, theta)])
    J0 = np.asarray(full(q0[theta_index])[1])
    _, R, pivots = scipy.linalg.qr(J0.T, pivoting=True)
    diagonal = np.abs(np.diag(R))
    rank = int(np.sum(diagonal > RANK_RTOL * max(diagonal.max(initial=0.0), 1e-300)))
    rows = np.sort(pivots[:rank])
    reduced = compile_function(
        ca.Function(
            "closure_theta_rows",
            [theta],
            [residual[rows.tolist()], ca.jacobian(residual, theta)[rows.tolist(), :]],
        )
    )
    n = theta_index.size
    report(
        f"parallel mechanism: {n} joints, {rank} independent closure rows, "
        f"{n - rank} degrees of freedom"
    )

    # the goal configuration: each finger onto the goal pose
    T_goal = np.asarray(problem.goal.T_PO)
    theta_goal = []
    for i, finger in enumerate(system.fingers):
        T_FO = np.asarray(
            contact_transform(system.object_surface, finger.tip, q0[system.phi_slice(i)])
        )
        found, error = finger.chain.inverse_kinematics(
            T_goal @ se3.inverse(T_FO), q0[system.theta_slice(i)]
        )
        if error > CLOSURE_TOL:
            return finish(
                PlanStatus.INFEASIBLE,
                f"the goal pose is out of reach of {finger.name} "
                f"(inverse kinematics stops {error:.3g} m or rad short)",
            )
        theta_goal.append(found)
    theta_goal = np.concatenate(theta_goal)
    lower = np.concatenate([f.chain.lower for f in system.fingers])
    upper = np.concatenate([f.chain.upper for f in system.fingers])
    if np.any(theta_goal < lower) or np.any(theta_goal > upper):
        return finish(PlanStatus.INFEASIBLE, "the goal pose needs joint values beyond their limits")

    scene = problem.collision_scene()
    evaluator = LimitEvaluator(
        system,
        problem.mu,
        problem.torsional_mu,
        problem.characteristic_length,
        problem.fingertip_patches,
        problem.object_patch,
    )

    def configuration(th: np.ndarray) -> np.ndarray:
        out = q0.copy()
        out[theta_index] = th
        return out

    def valid(th: np.ndarray) -> bool:
        if np.any(th < lower) or np.any(th > upper):
            return False
        q_th = configuration(th)
        T_PO = system.extended_compiled(q_th)[0][:, :4]
        scene.set_poses(problem.body_poses(q_th, T_PO))
        return scene.solidity().ok

    constraint = KernelConstraint(reduced, n, rank)
    constraint.setTolerance(PROJECTION_TOL)
    constraint.setMaxIterations(PROJECTION_ITERATIONS)
    step = MAX_STEP_FRACTION * float(np.max(upper - lower))

    def densify(xa: np.ndarray, xb: np.ndarray) -> list[np.ndarray] | None:
        """Points of the straight piece xa -> xb (xb included), each projected onto the
        manifold and valid; None when one is not."""
        pieces = max(int(np.ceil(np.abs(xb - xa).max() / step)), 1)
        out = []
        for j in range(1, pieces + 1):
            x = (1 - j / pieces) * xa + (j / pieces) * xb
            if not constraint.project(x) or not valid(x):
                return None
            out.append(x)
        return out

    densify.n = n
    for label, th in (("start", q0[theta_index]), ("goal", theta_goal)):
        if not valid(th):
            return finish(PlanStatus.INFEASIBLE, f"the {label} configuration collides")

    ambient = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for k in range(n):
        bounds.setLow(k, float(lower[k]))
        bounds.setHigh(k, float(upper[k]))
    ambient.setBounds(bounds)
    space = ob.ProjectedStateSpace(ambient, constraint)
    info = ob.ConstrainedSpaceInformation(space)
    setup = og.SimpleSetup(info)
    setup.setStateValidityChecker(lambda s: bool(valid(np.array([s[k] for k in range(n)]))))
    info.setMotionValidator(_StraightProjectedMotion(info, densify))
    start, goal = space.allocState(), space.allocState()
    start.copy([float(v) for v in q0[theta_index]])
    goal.copy([float(v) for v in theta_goal])
    setup.setStartAndGoalStates(start, goal)
    planner = og.RRTConnect(info)
    setup.setPlanner(planner)
    remaining = max(limit - (time.perf_counter() - started), 0.1)
    if not setup.solve(remaining) or not setup.haveExactSolutionPath():
        return finish(
            PlanStatus.INFEASIBLE,
            f"no collision-free path on the closure manifold within {limit:g} s",
        )
    setup.simplifySolution()
    path = setup.getSolutionPath()
    corners = [np.array([v[k] for k in range(n)]) for v in path.getStates()]
    thetas = [corners[0]]
    for xa, xb in itertools.pairwise(corners):
        piece = densify(xa, xb)
        if piece is None:
            return finish(
                PlanStatus.INFEASIBLE,
                "a path edge does not project onto the closure manifold or collides",
            )
        thetas.extend(piece)
    thetas = np.array(thetas)
    for th in thetas:
        if np.abs(reduced(th)[0]).max() > CLOSURE_TOL:
            return finish(PlanStatus.INFEASIBLE, "the interpolated path leaves the manifold")
        if not valid(th):
            return finish(
                PlanStatus.INFEASIBLE,
                "the interpolated path leaves the manifold or "
                "collides (OMPL's motion check missed it)",
            )
    thetas[-1] = theta_goal
    keep = np.r_[True, np.abs(np.diff(thetas, axis=0)).max(axis=1) > 0]  # no zero-length steps
    thetas = thetas[keep]
    times = jumps.timed(thetas, np.asarray(problem.joint_velocity_limits))
    qs = np.array([configuration(th) for th in thetas])
    T_PO = np.array([system.extended_compiled(qk)[0][:, :4] for qk in qs])
    closure = np.array([np.abs(system.closure_compiled(qk)[0]).max(initial=0.0) for qk in qs])
    theta_dot = np.gradient(thetas, times, axis=0)
    theta_dot[0] = theta_dot[-1] = 0.0
    margins, where = [], []
    for qk in qs:
        scene.set_poses(problem.body_poses(qk, system.extended_compiled(qk)[0][:, :4]))
        tight = evaluator(qk, scene).tightest
        margins.append(tight.value)
        where.append(f"{tight.kind}:{tight.where}")
    segment = Segment(
        SegmentKind.VELOCITY,
        times,
        qs,
        theta_dot,
        T_PO,
        np.ones(system.m, dtype=bool),
        closure,
        np.zeros(len(times)),
        np.array(margins),
        tuple(where),
        None,
        "goal",
    )
    report(f"segment 1: within the mode, {len(times)} states, {times[-1]:.3g} s")
    return finish(PlanStatus.PLANNED, "", (segment,))
