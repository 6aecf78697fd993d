"""Transit (paper §3.4): the free finger leaves along the contact normal, travels in joint space
with OMPL's RRTConnect clear of collisions (FCL), and approaches along the new contact normal."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from hyperjump.models.chain import JointType
from hyperjump.models.tolerances import (
    BOUNDED_START_RTOL,
    LIFT_TOL,
    LSQ_TOL,
)
from hyperjump.planner.search.manifold import (
    box_space,
    rrt_connect,
)
from hyperjump.planner.stopwatch import search_clock
from hyperjump.problems import Problem

log = logging.getLogger(__name__)

#: How far the free fingertip retreats along the contact normal before it travels, and
#: stands off before it approaches (m).
LIFT_DISTANCE = 2e-3
#: Distance checks OMPL may make for one transit (count).
TRANSIT_CHECKS = 20_000
#: A checked point of a transit keeps this much more (m) than the clearance from
#: every other body; between checks the clearance itself holds (``_ConservativeMotion``).
TRANSIT_MARGIN = 1e-4


@dataclass(frozen=True)
class Transit:
    """A jump's path of the free finger's joints.

    Attributes
    ----------
    path : (k, n_i)
        Corners in joint space: the contact, the lifted point, OMPL's path, the point before
        the approach, the new contact; straight in joint space between them.
    lift, approach
        The indices of the lifted point and of the point the approach starts from: between
        them the fingertip keeps the clearance from the object; before and after it leaves or
        nears its contact.
    """

    path: np.ndarray
    lift: int
    approach: int


def _finger_bodies(problem: Problem, finger: int) -> list[str]:
    return [b.name for b in problem.bodies if b.finger == finger]


def _lifted(problem: Problem, q: np.ndarray, finger: int, T_PO: np.ndarray) -> np.ndarray | None:
    """Joint values with the fingertip moved by ``LIFT_DISTANCE`` along the object's outward
    normal at the finger's contact (away from the object): the whole pose for a finger of six
    joints or more, else the fingertip's position alone (``Chain.inverse_position``; a finger
    with fewer joints cannot keep its orientation), within the joint limits (when those steps
    leave them, the position alone by bounded least squares); None when it is not reachable."""
    system = problem.system
    chain = system.fingers[finger].chain
    theta = q[system.theta_slice(finger)]
    u_o = q[system.phi_slice(finger)][:2]
    normal = T_PO[:3, :3] @ np.asarray(system.object_surface.gauss_frame(u_o))[:3, 2]
    T = chain.forward_compiled(theta)[0].copy()
    T[:3, 3] += LIFT_DISTANCE * normal
    if chain.n_joints >= 6:
        lifted, error = chain.inverse_kinematics(T, theta)
    else:  # a finger with fewer joints cannot keep its orientation: the position alone
        lifted, error = chain.inverse_position(T[:3, 3], theta, LIFT_TOL)
    lower, upper = chain.lower, chain.upper
    if error <= LIFT_TOL and np.all(lifted >= lower) and np.all(lifted <= upper):
        return lifted
    # a finger at a joint limit is lifted past it by the steps above: the position within the
    # limits instead (a redundant finger has room to spare)
    target = T[:3, 3]

    def point_jacobian(x: np.ndarray) -> np.ndarray:
        T_k, J_k = chain.forward_compiled(x)
        return T_k[:3, :3] @ np.asarray(J_k).reshape(6, -1)[:3]  # palm-frame point velocity

    span = np.where(np.isfinite(upper - lower), upper - lower, 1.0)
    start = np.clip(theta, lower + BOUNDED_START_RTOL * span, upper - BOUNDED_START_RTOL * span)
    fit = least_squares(
        lambda x: chain.forward_compiled(x)[0][:3, 3] - target,
        start,
        jac=point_jacobian,
        bounds=(lower, upper),
        xtol=LSQ_TOL,
        ftol=LSQ_TOL,
        gtol=LSQ_TOL,
    )
    return fit.x if np.abs(fit.fun).max() < LIFT_TOL else None


def _displacement_bounds(problem: Problem, finger: int) -> np.ndarray:
    """Per joint of the finger, a bound (m per m or rad) on how far any point of the finger's
    collision bodies moves when that joint moves by a unit: 1 for a prismatic joint, for a
    revolute one the reach beyond it (the joint origins after it, the end frame and the
    bodies' shapes), whatever the configuration."""
    chain = problem.system.fingers[finger].chain
    reach = max(
        (s.reach for b in problem.bodies if b.finger == finger for s in b.shapes), default=0.0
    )
    offsets = [float(np.linalg.norm(j.origin[:3, 3])) for j in chain.joints]
    offsets.append(float(np.linalg.norm(chain.end[:3, 3])))
    weights = []
    for j, joint in enumerate(chain.joints):
        if joint.kind is JointType.PRISMATIC:
            weights.append(1.0)
        else:
            weights.append(sum(offsets[j + 1 :]) + reach)
    return np.array(weights)


class _ConservativeMotion:
    """A straight motion in joint space is valid when every point of it keeps the finger's
    clearance: from each checked point it advances by the gap there divided by the most any
    point of the finger moves per unit of the motion (``_displacement_bounds``), so nothing
    between checks can come closer than the clearance (conservative advancement); each
    checked point must keep ``TRANSIT_MARGIN`` more, which bounds the number of checks."""

    def __init__(self, gap, weights: np.ndarray, checks: list[int]) -> None:
        self._gap, self._weights, self._checks = gap, weights, checks

    def clear(self, a: np.ndarray, b: np.ndarray) -> bool:
        """The straight motion from a to b in joint space keeps the clearance."""
        length = float(self._weights @ np.abs(b - a))  # the most a point moves (m)
        tau = 0.0
        while True:
            self._checks[0] += 1
            g = self._gap(a + tau * (b - a))
            if g < TRANSIT_MARGIN:
                return False
            if tau >= 1.0 or length == 0.0:
                return True
            tau = min(1.0, tau + g / length)


def _shortcut(states: list[np.ndarray], clear) -> list[np.ndarray]:
    """A shorter path through the same states: from each kept state, straight on to the
    farthest later one that ``clear(a, b)`` allows (the next one always was). Deterministic,
    and a few motion checks per state where OMPL's simplifier made thousands."""
    out, i = [states[0]], 0
    while i < len(states) - 1:
        j = len(states) - 1
        while j > i + 1 and not clear(states[i], states[j]):
            j -= 1
        out.append(states[j])
        i = j
    return out


def transit(
    problem: Problem,
    q_from: np.ndarray,
    q_to: np.ndarray,
    finger: int,
    T_PO: np.ndarray,
    deadline: float = math.inf,
) -> Transit | None:
    """The free finger's joint-space path from q_from to q_to (``Transit``), or None.

    Lift along the old contact normal, OMPL RRTConnect keeping the clearance from every other
    body (``Problem.solidity``), approach along the new normal. The object is held at T_PO;
    ``deadline`` is on the search clock (``planner.stopwatch.search_clock``).
    """
    system = problem.system
    chain = system.fingers[finger].chain
    n = chain.n_joints
    theta_a, theta_b = q_from[system.theta_slice(finger)], q_to[system.theta_slice(finger)]
    lift_a, lift_b = _lifted(problem, q_from, finger, T_PO), _lifted(problem, q_to, finger, T_PO)
    if lift_a is None or lift_b is None:
        log.debug("transit of %s: cannot lift along the normal", system.fingers[finger].name)
        return None
    mine = _finger_bodies(problem, finger)
    q_work = q_from.copy()

    def gap(theta: np.ndarray) -> float:
        """The solidity margin (m) of the free finger's bodies, the fingertip kept clear of
        the object too."""
        q_work[system.theta_slice(finger)] = theta
        return problem.solidity(q_work, T_PO, transit=finger, bodies=mine).value

    def clear(theta: np.ndarray) -> bool:
        return gap(theta) >= TRANSIT_MARGIN

    for name, theta in (("lift", lift_a), ("approach", lift_b)):
        if not clear(theta):
            log.debug("transit of %s: the %s point is not clear", chain, name)
            return None
    lower = np.maximum(chain.lower, np.minimum(lift_a, lift_b) - 0.1)
    upper = np.minimum(chain.upper, np.maximum(lift_a, lift_b) + 0.1)
    checks = [0]

    def valid(theta: np.ndarray) -> bool:
        checks[0] += 1
        return clear(theta)

    def place(state, theta: np.ndarray) -> None:
        for j in range(n):
            state[j] = float(theta[j])

    motion = _ConservativeMotion(gap, _displacement_bounds(problem, finger), checks)
    states = rrt_connect(
        box_space(lower, upper),
        lambda state: np.array([state[j] for j in range(n)]),
        valid,
        place,
        lift_a,
        lift_b,
        lambda: checks[0] >= TRANSIT_CHECKS or search_clock() > deadline,
        motion=motion.clear,
    )
    if states is None:
        return None
    middle = np.array(_shortcut(states, motion.clear))
    # middle runs from lift_a to lift_b: the lift and the approach are its first and last pieces
    return Transit(np.vstack([theta_a, middle, theta_b]), 1, len(middle))
