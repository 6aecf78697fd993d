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

from hyperjump.models import se3
from hyperjump.models.compiled import compile_function
from hyperjump.models.contact import contact_transform
from hyperjump.models.contact_types import ContactType
from hyperjump.models.limits import joint_margin_values
from hyperjump.models.motion import pose_error
from hyperjump.models.tolerances import (
    CLOSURE_TOL,
    OMPL_STATE_PROJECTION_ITERATIONS,
    PROJECTION_TOL,
    RANK_RTOL,
)
from hyperjump.planner.plan import Plan, PlanStatus, Segment, SegmentEnd
from hyperjump.planner.search.manifold import KernelConstraint, box_space, rrt_connect, seed_ompl
from hyperjump.planner.segments import SegmentBuilder
from hyperjump.planner.timing.rest_to_rest import at_velocity_limits
from hyperjump.problems import Problem

log = logging.getLogger(__name__)

#: Contact types that keep every contact coordinate fixed (no rolling, no sliding).
FIXED_CONTACTS = (ContactType.ADHESIVE, ContactType.RIGID_CONFORMING)
#: The longest step between checked (and returned) path states, as a fraction of the joint
#: space's extent.
MAX_STEP_FRACTION = 0.005


class WithinModePlanner:
    """A parallel mechanism's search on its closure manifold (every contact fixed)."""

    name = "within_mode"
    description = "adhesive or rigid contacts: OMPL on the parallel mechanism's closure manifold"

    def applies(self, problem: Problem) -> str | None:
        """None when every contact is adhesive or rigid conforming (else why not)."""
        moving = [c.value for c in problem.system.contact_types if c not in FIXED_CONTACTS]
        if moving:
            return f"contacts that roll or slide ({', '.join(sorted(set(moving)))})"
        return None

    def plan(
        self,
        problem: Problem,
        *,
        seed: int,
        time_limit: float,
        progress: Callable[[str], None] | None = None,
    ) -> Plan:
        """Move the object through the goal's poses (the ends of its path's pieces) with the
        contacts fixed, around the obstacles."""
        return plan_within_mode(problem, seed=seed, time_limit=time_limit, progress=progress)


def plan_within_mode(
    problem: Problem,
    *,
    seed: int | None = None,
    time_limit: float | None = None,
    progress: Callable[[str], None] | None = None,
) -> Plan:
    """Move the object through the goal's poses with the contacts fixed, around the
    obstacles: one segment per pose (OMPL RRTConnect on the closure manifold)."""
    started = time.perf_counter()
    report = progress or (lambda message: None)
    seed = problem.seed if seed is None else int(seed)
    limit = problem.time_limit if time_limit is None else float(time_limit)
    seed_ompl(seed)
    system = problem.system
    names = tuple(f.name for f in system.fingers)
    joints = tuple(tuple(j.name for j in f.chain.joints) for f in system.fingers)
    path = problem.goal.path(problem.T_PO0, problem.length_scale)
    segments: list[Segment] = []

    def finish(status: PlanStatus, reason: str) -> Plan:
        error = None
        if segments:
            error = pose_error(path.T_end, segments[-1].T_PO[-1])
        done = len(segments) == len(path.pieces)
        return Plan(
            status,
            reason,
            names,
            joints,
            tuple(segments),
            seed,
            time.perf_counter() - started,
            0.0,
            progress=path.length if done else float(path.boundaries[len(segments)]),
            goal_length=path.length,
            goal_error=error,
        )

    mechanism = _Mechanism(problem)
    report(
        f"parallel mechanism: {mechanism.n} joints, {mechanism.rank} independent closure rows, "
        f"{mechanism.n - mechanism.rank} degrees of freedom"
    )
    theta, t = np.array(problem.q0)[system.theta_index], 0.0
    for k, piece in enumerate(path.pieces):
        remaining = max(limit - (time.perf_counter() - started), 0.1)
        found = mechanism.connect(theta, piece.T_end, remaining)
        if isinstance(found, str):
            return finish(PlanStatus.INFEASIBLE, found)
        segment = mechanism.segment(found, t, float(path.boundaries[k + 1]))
        segments.append(segment)
        theta, t = found[-1], float(segment.t[-1])
        report(f"segment {k + 1}: within the mode, {len(found)} states, {segment.t[-1]:.3g} s")
    return finish(PlanStatus.PLANNED, "")


class _Mechanism:
    """The parallel mechanism of a task: θ with φ fixed, its independent closure rows."""

    def __init__(self, problem: Problem) -> None:
        self.problem = problem
        system = problem.system
        self.q0 = np.array(problem.q0)
        self.theta_index = system.theta_index
        n = self.n = self.theta_index.size
        # the closure residual of θ with φ fixed, on independent rows
        theta = ca.SX.sym("theta", n)
        q = ca.SX(ca.DM(self.q0))
        for k, index in enumerate(self.theta_index):
            q[int(index)] = theta[k]
        residual = system.closure_residual(q)
        full = ca.Function("closure_theta", [theta], [residual, ca.jacobian(residual, theta)])
        J0 = np.asarray(full(self.q0[self.theta_index])[1])
        _, R, pivots = scipy.linalg.qr(J0.T, pivoting=True)
        diagonal = np.abs(np.diag(R))
        self.rank = int(np.sum(diagonal > RANK_RTOL * max(diagonal.max(initial=0.0), 1e-300)))
        rows = np.sort(pivots[: self.rank]).tolist()
        self.reduced = compile_function(
            ca.Function(
                "closure_theta_rows",
                [theta],
                [residual[rows], ca.jacobian(residual, theta)[rows, :]],
            )
        )
        self.lower = np.concatenate([f.chain.lower for f in system.fingers])
        self.upper = np.concatenate([f.chain.upper for f in system.fingers])
        self.builder = SegmentBuilder(problem)
        self.constraint = KernelConstraint(self.reduced, n, self.rank)
        self.constraint.setTolerance(PROJECTION_TOL)
        self.constraint.setMaxIterations(OMPL_STATE_PROJECTION_ITERATIONS)
        self.step = MAX_STEP_FRACTION * float(np.max(self.upper - self.lower))

    def configuration(self, th: np.ndarray) -> np.ndarray:
        out = self.q0.copy()
        out[self.theta_index] = th
        return out

    def within_joint_limits(self, q: np.ndarray) -> bool:
        """Every joint-limit margin (``models.limits.joint_margin_values``) at q (n_q,) is >= 0."""
        margins, _ = joint_margin_values(self.problem.system, q)
        return not np.any(margins < 0)

    def valid(self, th: np.ndarray) -> bool:
        q_th = self.configuration(th)
        return self.within_joint_limits(q_th) and self.problem.solidity(q_th).value >= 0

    def densify(self, xa: np.ndarray, xb: np.ndarray) -> list[np.ndarray] | None:
        """Points of the straight piece xa -> xb (xb included), each projected onto the
        manifold and valid; None when one is not."""
        pieces = max(int(np.ceil(np.abs(xb - xa).max() / self.step)), 1)
        out = []
        for j in range(1, pieces + 1):
            x = (1 - j / pieces) * xa + (j / pieces) * xb
            if not self.constraint.project(x) or not self.valid(x):
                return None
            out.append(x)
        return out

    def goal_joints(self, T_goal: np.ndarray) -> np.ndarray | str:
        """θ with every finger on the object at T_goal (inverse kinematics), or why not."""
        system = self.problem.system
        found = []
        for i, finger in enumerate(system.fingers):
            T_FO = np.asarray(
                contact_transform(system.object_surface, finger.tip, self.q0[system.phi_slice(i)])
            )
            theta, error = finger.chain.inverse_kinematics(
                T_goal @ se3.inverse(T_FO), self.q0[system.theta_slice(i)]
            )
            if error > CLOSURE_TOL:
                return (
                    f"the goal pose is out of reach of {finger.name} "
                    f"(inverse kinematics stops {error:.3g} m or rad short)"
                )
            found.append(theta)
        theta = np.concatenate(found)
        if not self.within_joint_limits(self.configuration(theta)):
            return "the goal pose needs joint values beyond their limits"
        return theta

    def connect(
        self, theta_start: np.ndarray, T_goal: np.ndarray, time_limit: float
    ) -> np.ndarray | str:
        """Joint values (k, n) from theta_start to the object at T_goal on the manifold, each
        valid, or why not."""
        n = self.n
        theta_goal = self.goal_joints(T_goal)
        if isinstance(theta_goal, str):
            return theta_goal
        for label, th in (("start", theta_start), ("goal", theta_goal)):
            if not self.valid(th):
                return f"the {label} configuration collides"
        ambient = box_space(self.lower, self.upper)  # kept alive beside the projected space
        space = ob.ProjectedStateSpace(ambient, self.constraint)
        corners = rrt_connect(
            space,
            lambda state: np.array([state[k] for k in range(n)]),
            self.valid,
            lambda state, theta: state.copy([float(v) for v in theta]),
            theta_start,
            theta_goal,
            time_limit,
            info=ob.ConstrainedSpaceInformation(space),
            # the straight piece in θ, projected (densify): the curve the returned path
            # follows, so that what OMPL accepted is what is written
            motion=lambda xa, xb: self.densify(xa, xb) is not None,
            simplify=True,
        )
        if corners is None:
            return f"no collision-free path on the closure manifold within {time_limit:.3g} s"
        thetas = [corners[0]]
        for xa, xb in itertools.pairwise(corners):
            piece = self.densify(xa, xb)
            if piece is None:
                return "a path edge does not project onto the closure manifold or collides"
            thetas.extend(piece)
        thetas = np.array(thetas)
        for th in thetas:
            if np.abs(self.reduced(th)[0]).max() > CLOSURE_TOL or not self.valid(th):
                return (
                    "the interpolated path leaves the manifold or collides "
                    "(OMPL's motion check missed it)"
                )
        thetas[0], thetas[-1] = theta_start, theta_goal
        keep = np.r_[True, np.abs(np.diff(thetas, axis=0)).max(axis=1) > 0]  # no zero steps
        return thetas[keep]

    def segment(self, thetas: np.ndarray, t0: float, progress: float) -> Segment:
        """The segment along joint values (k, n), timed at the joint velocity limits."""
        times = at_velocity_limits(thetas, np.asarray(self.problem.joint_velocity_limits))
        qs = np.array([self.configuration(th) for th in thetas])
        theta_dot = np.gradient(thetas, times, axis=0)
        theta_dot[0] = theta_dot[-1] = 0.0
        q_dot = np.zeros_like(qs)
        q_dot[:, self.theta_index] = theta_dot
        return self.builder.velocity(
            t=t0 + times,
            q=qs,
            q_dot=q_dot,
            theta_dot=theta_dot,
            event=SegmentEnd.GOAL,
            progress=np.full(len(times), progress),
        )
