"""Re-engagement (paper §3.4): where the released finger touches again, by deterministic seeds,
then candidates drawn on the closure manifold, ranked, verified by the look-ahead and refined."""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache, cached_property, cmp_to_key

import casadi as ca
import numpy as np

from hyperjump.models import se3
from hyperjump.models.contact import contact_equations, contact_guess
from hyperjump.models.contact_types import virtual_joint_basis
from hyperjump.models.limits import LimitEvaluator
from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    CLOSURE_TOL,
    EXTENT_FLOOR,
    OPPOSITE_SEED_TOL,
    POSE_SOLVE_ITERATIONS,
    POSE_SOLVE_TOL,
    RANK_RTOL,
    RATE_FLOOR_RTOL,
    REFINE_CONSTR_VIOL_TOL,
    REFINE_IPOPT_TOL,
    REFINE_SNAP_TOL,
    ROOM_TIE_RTOL,
    START_MARGIN_TOL,
)
from hyperjump.planner.search.jumps.lookahead import Motion, finger_limits, lookahead, run_to_limit
from hyperjump.planner.search.jumps.release import holding_check
from hyperjump.planner.search.manifold import (
    BatchKernel,
    KernelConstraint,
    plan_generator,
    sample_manifold,
    sample_projected,
)
from hyperjump.planner.stopwatch import measure, measured, search_clock
from hyperjump.problems import Problem

log = logging.getLogger(__name__)

#: A re-engagement must let the next segment run for at least this fraction of the horizon.
MIN_ROOM = 1e-3
#: Refinements a round may try for each candidate it must verify (count).
REFINEMENTS_PER_VERIFIED = 4
#: How far (m or rad) from where they are the released finger's joints are sampled.
REACH = 0.5


@dataclass(frozen=True)
class Reengagement:
    """Where the released finger touches again.

    Attributes
    ----------
    q : (n_q,)
        The new configuration of the whole system (the object where it was held).
    rooms : tuple of float
        Per finger, the look-ahead progress before one of its limits is crossed.
    travel : float
        Distance between the fingertip origins before and after (m).
    candidates, attempts
        Valid samples scored, and manifold draws made.
    refined
        True when the local refinement improved on the best sample.
    """

    q: np.ndarray
    rooms: tuple[float, ...]
    travel: float
    candidates: int
    attempts: int
    refined: bool


#: The deterministic re-engagements (``_opposite_seeds``): the fingertip's position turned
#: about the object's origin by these rotations of the object's frame (a point reflection,
#: then half turns about the object's body x, y and z axes).
OPPOSITE_ROTATIONS = (
    -np.eye(3),
    np.diag([1.0, -1.0, -1.0]),
    np.diag([-1.0, 1.0, -1.0]),
    np.diag([-1.0, -1.0, 1.0]),
)


def _opposite_seeds(
    problem: Problem, q: np.ndarray, release: int, T_PO: np.ndarray
) -> list[np.ndarray]:
    """Deterministic candidates besides the random ones: the fingertip moved to the points
    opposite its present one (same orientation), ``OPPOSITE_ROTATIONS`` about the object's
    origin: through the origin, and across each of the object's body axes (on a body of
    revolution, the half turn about its axis keeps the axial coordinate and goes to the other
    side: the paper's re-engagements, eqs. 57, 79 and 86). Each with the contact coordinates
    that touch there (a grid guess, ``contact_guess``, then Gauss-Newton on the released
    finger's pose, eq. 32: first with the joints kept, then with them too, where the turned
    fingertip does not quite touch); those that do not close, or repeat an earlier one, are
    left out.
    An opposite contact is what a grasp that goes on turning usually needs, and random
    samples of it can be rare."""
    system = problem.system
    finger = system.fingers[release]
    chain = finger.chain
    theta = q[system.theta_slice(release)]
    T_PF_now = chain.forward_compiled(theta)[0]
    R_PO, centre = T_PO[:3, :3], T_PO[:3, 3]
    tip_patch = problem.fingertip_patches.get(finger.name, (finger.tip.u_range, finger.tip.v_range))
    single = system.subsystem((release,))
    seeds: list[np.ndarray] = []
    for rotation in OPPOSITE_ROTATIONS:
        T_PF = T_PF_now.copy()
        T_PF[:3, 3] = centre + R_PO @ rotation @ R_PO.T @ (T_PF_now[:3, 3] - centre)
        if chain.n_joints >= 6:
            theta_seed, error = chain.inverse_kinematics(T_PF, theta)
        else:  # the orientation cannot be kept: the position alone
            theta_seed, error = chain.inverse_position(T_PF[:3, 3], theta)
        if error > OPPOSITE_SEED_TOL:
            continue
        T_PF = chain.forward_compiled(theta_seed)[0]
        T_FO = se3.inverse(T_PF) @ T_PO
        phi = contact_guess(
            system.object_surface, problem.object_patch, finger.tip, tip_patch, T_FO
        )
        # where the turned fingertip touches, the contact there with the joints kept; where
        # it does not quite touch, the joints move as well
        x = _polish(single, np.r_[theta_seed, phi], T_PO, moving=slice(chain.n_joints, None))
        x = _polish(single, x, T_PO)
        error = float(np.abs(single.pose_compiled(x, T_PO.ravel(order="F"))[0]).max())
        if error >= CLOSURE_TOL:
            continue
        if any(
            np.allclose(x[: chain.n_joints], y[: chain.n_joints], rtol=0, atol=OPPOSITE_SEED_TOL)
            for y in seeds
        ):
            continue
        seeds.append(x)
    return seeds


def _rank_key(
    rooms: Sequence[float], own: float, travel: float, horizon: float
) -> tuple[float, ...]:
    """Sort values, larger is better, compared by ``_compare``: the look-ahead rooms smallest
    first (max-min), then the released finger's own room to its first limit (which the
    look-ahead's rooms may cut short at a coupled limit, form closure or solidity), then
    short travel."""
    return (*sorted(rooms), own, -travel)


def _compare(a: Sequence[float], b: Sequence[float], horizon: float) -> int:
    """Lexicographic comparison of two ``_rank_key`` values; rooms (all but the last entry)
    within ``ROOM_TIE_RTOL`` of the horizon count as equal, so that the next entry decides."""
    tie = ROOM_TIE_RTOL * horizon
    for k, (x, y) in enumerate(zip(a, b, strict=True)):
        if k < len(a) - 1 and abs(x - y) <= tie:
            continue
        if x != y:
            return 1 if x > y else -1
    return 0


def _limit_box(problem: Problem, release: int) -> tuple[np.ndarray, np.ndarray]:
    """The limits of the released finger's [θ; φ]: its joint limits and legal patches, as
    the task gives them (infinite where a coordinate is free or periodic; ψ has none)."""
    finger = problem.system.fingers[release]
    tip = problem.fingertip_patches.get(finger.name, (finger.tip.u_range, finger.tip.v_range))
    ranges = [*problem.object_patch, *tip]
    lower = np.r_[finger.chain.lower, [r[0] for r in ranges], -math.inf]
    upper = np.r_[finger.chain.upper, [r[1] for r in ranges], math.inf]
    return lower, upper


def _sampling_box(
    problem: Problem, q: np.ndarray, release: int, limits: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """A finite box for OMPL around the limits: joints within ``REACH`` of where they are; a
    coordinate that the patch leaves unbounded both ways (periodic, as the task says) within a
    period either side of where it is, the period being the surface's own coordinate range
    (ψ: 2π), so that no re-engagement sits on the box's edge (a contact on the opposite side
    of a cylinder, v + π r, would, in the surface's own box); any other coordinate within the
    surface's own box."""
    system = problem.system
    finger = system.fingers[release]
    x = q[system.finger_slice(release)]
    n = finger.n_joints
    own = [
        *(system.object_surface.u_range, system.object_surface.v_range),
        finger.tip.u_range,
        finger.tip.v_range,
        (-math.pi, math.pi),
    ]
    fallback_lower = np.r_[x[:n] - REACH, [r[0] for r in own]]
    fallback_upper = np.r_[x[:n] + REACH, [r[1] for r in own]]
    lower, upper = limits
    periodic = np.isinf(lower) & np.isinf(upper)
    periodic[:n] = False
    width = np.r_[np.zeros(n), [r[1] - r[0] for r in own]]
    fallback_lower = np.where(periodic, x - width, fallback_lower)
    fallback_upper = np.where(periodic, x + width, fallback_upper)
    lower = np.where(np.isfinite(lower), np.maximum(lower, fallback_lower), fallback_lower)
    upper = np.where(np.isfinite(upper), np.minimum(upper, fallback_upper), fallback_upper)
    return lower, upper


def _pattern(
    rate: np.ndarray, limits: tuple[np.ndarray, np.ndarray], horizon: float, scale: np.ndarray
) -> tuple[int, ...]:
    """Per coordinate: +1 moving up towards a finite limit, -1 moving down towards one, 0
    when it hardly moves over the horizon (``RATE_FLOOR_RTOL``) or nothing limits it that way."""
    lower, upper = limits
    out = []
    for r, lo, hi, sc in zip(rate, lower, upper, scale, strict=True):
        if abs(r) * horizon <= RATE_FLOOR_RTOL * sc:
            out.append(0)
        elif r > 0:
            out.append(1 if math.isfinite(hi) else 0)
        else:
            out.append(-1 if math.isfinite(lo) else 0)
    return tuple(out)


@cache
def _rates(system: GraspedSystem, release: int) -> tuple[ca.Function, ca.Function]:
    """The released finger's coordinate rates under object-velocity control, as CasADi
    functions (x = [θ; φ] of the finger, v the object body twist) -> ẋ: eq. 50 solved for
    [θ̇; ṽ_cr] (minimum norm), ṽ_c = B ṽ_cr, φ̇ from the contact equations. Returns the
    symbolic-capable function and a compiled one for numbers."""
    single = system.subsystem((release,))
    n = single.n_q
    x, v = ca.SX.sym("x", n), ca.SX.sym("v", 6)
    finger = single.fingers[0]
    J = single.reduced_extended_jacobian(x, 0)
    z = ca.mtimes(J.T, ca.solve(ca.mtimes(J, J.T), v))  # minimum norm (J has rank 6)
    basis = ca.DM(virtual_joint_basis(single.contact_types[0]))
    v_c = ca.mtimes(basis, z[finger.n_joints :])
    phi_dot = contact_equations(system.object_surface, finger.tip, x[finger.n_joints :], v_c)
    rates = ca.Function("rates", [x, v], [ca.vertcat(z[: finger.n_joints], phi_dot)])
    return rates, single.compile("rates", lambda: rates)


@cache
def _refiners(
    system: GraspedSystem, release: int, pattern: tuple[int, ...]
) -> tuple[ca.Function, ca.Function]:
    """Two IPOPT solvers on the released finger's manifold (object held at a parameter pose).

    Decision x = [θ; φ] of the finger and τ (progress). A coordinate moving up (``pattern`` +1) at
    rate ẋ_c(x) lasts (hi_c - x_c)/ẋ_c, one moving down (-1) lasts (x_c - lo_c)/(-ẋ_c);
    ``pattern`` 0 marks a coordinate that does not move (only its box holds):

    * ``room``: maximise τ subject to every coordinate lasting at least τ;
    * ``travel``: minimise |p_F(θ) - p0|² subject to every coordinate lasting at least τ_min.

    Parameters p: [vec(T_PO) (16); p0 (3); v (6); lower (n); upper (n); L (1); τ_min (1)],
    L (m) the length that scales the travel objective to order one (IPOPT's tolerances are
    absolute: an objective of 1e-4 m² would stop ~1e-7 m short of the optimum).
    """
    single = system.subsystem((release,))
    n = single.n_q
    x, tau = ca.SX.sym("x", n), ca.SX.sym("tau")
    p = ca.SX.sym("p", 27 + 2 * n)
    v, lower, upper = p[19:25], p[25 : 25 + n], p[25 + n : 25 + 2 * n]
    rate = _rates(system, release)[0](x, v)
    finger = single.fingers[0]
    p_F = finger.chain.forward(x[: finger.n_joints])[:3, 3]
    pose = single.pose_residual(x, ca.reshape(p[:16], 4, 4))
    last = []
    for c, sign in enumerate(pattern):
        if sign > 0:
            last += [upper[c] - x[c] - tau * rate[c], x[c] - lower[c]]
        elif sign < 0:
            last += [x[c] - lower[c] + tau * rate[c], upper[c] - x[c]]
        else:
            last += [upper[c] - x[c], x[c] - lower[c]]
    options = {
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.tol": REFINE_IPOPT_TOL,
        "ipopt.constr_viol_tol": REFINE_CONSTR_VIOL_TOL,
    }
    variables = ca.vertcat(x, tau)
    g = ca.vertcat(pose, *last, tau - p[-1])
    room = ca.nlpsol("room", "ipopt", {"x": variables, "p": p, "f": -tau, "g": g}, options)
    travel = ca.nlpsol(
        "travel",
        "ipopt",
        {"x": variables, "p": p, "f": ca.sumsqr((p_F - p[16:19]) / p[-2]), "g": g},
        options,
    )
    return room, travel


def _refine(
    problem: Problem,
    q_candidate: np.ndarray,
    q_release: np.ndarray,
    release: int,
    T_PO: np.ndarray,
    twist: np.ndarray,
    horizon: float,
    bounds: tuple[np.ndarray, np.ndarray],
    limits: tuple[np.ndarray, np.ndarray],
) -> np.ndarray | None:
    """Give the released finger the most room along the motion, then the shortest travel
    (``_refiners``), starting from a candidate; None when a solve does not converge.
    ``bounds`` is the finite sampling box, ``limits`` the true limits (``_limit_box``)."""
    system = problem.system
    s = system.finger_slice(release)
    lower, upper = bounds
    n = lower.size
    rate = _rates(system, release)[1](q_candidate[s], twist)[0]
    pattern = _pattern(rate, limits, horizon, np.maximum(upper - lower, EXTENT_FLOOR))
    room, travel = _refiners(system, release, pattern)
    p0 = system.fingers[release].chain.forward(q_release[system.theta_slice(release)])[:3, 3]
    length = problem.characteristic_length or float(np.linalg.norm(p0)) or 1.0
    p = np.r_[T_PO.ravel(order="F"), p0, twist, lower, upper, length, 0.0]
    lbx, ubx = np.r_[np.full(n, -np.inf), 0.0], np.r_[np.full(n, np.inf), horizon]
    n_g = 6 + 2 * n + 1
    lbg, ubg = np.zeros(n_g), np.r_[np.zeros(6), np.full(n_g - 6, np.inf)]
    first = room(x0=np.r_[q_candidate[s], 0.0], p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    if not room.stats()["success"]:
        log.debug("room refinement: %s", room.stats()["return_status"])
        return None
    tau = float(first["x"][-1])
    p[-1] = tau * (1 - ROOM_TIE_RTOL)
    second = travel(x0=first["x"], p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    if not travel.stats()["success"]:
        log.debug("travel refinement: %s", travel.stats()["return_status"])
        return None
    x = np.asarray(second["x"]).ravel()[:n]
    # a coordinate the optimiser left on a bound (to its tolerance) sits exactly on it, and
    # the others close the chain again to rounding
    on_lower, on_upper = np.abs(x - lower) < REFINE_SNAP_TOL, np.abs(x - upper) < REFINE_SNAP_TOL
    x = np.where(on_lower, lower, np.where(on_upper, upper, x))
    x = _polish(system.subsystem((release,)), x, T_PO)
    log.debug("refinement: the released finger lasts %.9g (progress)", tau)
    q = q_candidate.copy()
    q[s] = x
    return q


@dataclass(frozen=True)
class _Candidate:
    """A re-engagement that passed verification: its configuration and its rank key."""

    q: np.ndarray
    key: tuple[float, ...]
    rooms: tuple[float, ...]
    refined: bool


class _Reengagement:
    """The stages of one re-engagement search (draw, rank, verify, refine): the state they
    share (the held object, the finger's manifold, its limits and sampling box)."""

    def __init__(
        self,
        problem: Problem,
        q: np.ndarray,
        release: int,
        motion: Motion,
        horizon: float,
        evaluator: LimitEvaluator,
    ) -> None:
        system = problem.system
        self.problem, self.q, self.release = problem, q, release
        self.motion, self.horizon = motion, horizon
        self.evaluator = evaluator
        self.T_PO = system.extended_compiled(q)[0][:, :4]  # q is closed: any finger gives it
        self.T_vec = self.T_PO.ravel(order="F")
        self.single = single = system.subsystem((release,))
        self.constraint = KernelConstraint(single.pose_compiled, single.n_q, 6, [self.T_vec])
        self.slice = system.finger_slice(release)
        self.limits = _limit_box(problem, release)
        self.lower, self.upper = _sampling_box(problem, q, release, self.limits)
        self.chain = system.fingers[release].chain
        self.p_before = self.chain.forward(q[system.theta_slice(release)])[:3, 3]
        self.twist = motion.twist
        keep = tuple(i for i in range(system.m) if i != release)
        self.own_limits = finger_limits(problem, release)
        #: the holding fingers' look-ahead, each finger to its first limit: the same for every
        #: candidate
        with measure("lookahead"):
            self.others = [
                run_to_limit(
                    problem,
                    i,
                    q[system.finger_slice(i)],
                    motion,
                    horizon,
                    finger_limits(problem, i),
                )
                for i in keep
            ]

    @property
    def hopeless(self) -> bool:
        """True when a holding finger cannot follow the motion or reaches one of its own limits
        within ``MIN_ROOM`` of the horizon: every candidate's next segment would then end there
        (a look-ahead room is at most the holding fingers' own, ``lookahead``), so ``verify``
        rejects every candidate, refined or not."""
        return any(run is None or run.rooms[0] < MIN_ROOM * self.horizon for run in self.others)

    def full(self, x: np.ndarray) -> np.ndarray:
        """The whole configuration with the released finger's [θ; φ] = x."""
        out = self.q.copy()
        out[self.slice] = x
        return out

    def closed(self, x: np.ndarray) -> bool:
        """Closed onto the held object: the pose residual (whose rotational part vanishes only
        at the identity, not at a half turn) within ``CLOSURE_TOL``."""
        r = self.single.pose_compiled(x, self.T_vec)[0]
        return bool(np.abs(r).max() <= CLOSURE_TOL)

    @measured("validity")
    def valid(self, x: np.ndarray) -> bool:
        """Closed, and every generalized joint limit of the new grasp holds (form closure and
        solidity included: the costly part, done for ranked candidates only)."""
        if not self.closed(x):
            return False
        tightest = self.problem.tightest_limit(self.evaluator, self.full(x), self.T_PO)
        return tightest.value >= -START_MARGIN_TOL

    def travel(self, x: np.ndarray) -> float:
        """Distance the fingertip origin moves (m)."""
        tip = self.chain.forward_compiled(x[: self.chain.n_joints])[0][:3, 3]
        return float(np.linalg.norm(tip - self.p_before))

    def coupled(self, q_full: np.ndarray, above: float = math.inf) -> float:
        """The margins that couple the fingers (form closure of the whole grasp, solidity):
        the smaller, exact where it is at most ``above``, else a bound above it."""
        solidity = self.problem.solidity(q_full).value
        return min(self.evaluator.closure(q_full, min(above, solidity)).value, solidity)

    @cached_property
    def rates(self) -> ca.Function:
        """The released finger's compiled coordinate rates (``_rates``), built when first
        needed: an unbeatable seed needs none."""
        return _rates(self.problem.system, self.release)[1]

    def own_room(self, x: np.ndarray) -> float:
        """The released finger's room to its limits along the motion at its present rates."""
        rate = self.rates(x, self.twist)[0]
        lower, upper = self.limits
        pattern = _pattern(rate, self.limits, self.horizon, self._extent)
        rooms = [
            (upper[c] - x[c]) / rate[c] if sign > 0 else (x[c] - lower[c]) / -rate[c]
            for c, sign in enumerate(pattern)
            if sign
        ]
        return float(min([self.horizon, *rooms]))

    @property
    def _extent(self) -> np.ndarray:
        return np.maximum(self.upper - self.lower, EXTENT_FLOOR)

    # -- the stages
    def draw(self, seeds: list[np.ndarray]) -> tuple[np.ndarray, int]:
        """Samples of the manifold strictly inside the limit box (``space``: projected, the
        batched sampler ``sample_projected``; atlas or tangent_bundle, OMPL's spaces), the
        deterministic seeds first; and the draws. Whether a sample is valid is decided later,
        in rank order."""
        settings = self.problem.settings
        if settings.space == "projected":
            samples = sample_projected(
                BatchKernel(self.single.pose_batch_compiled, self.single.n_q, 6, [self.T_vec]),
                self.lower,
                self.upper,
                self.closed,
                settings.candidates,
                plan_generator(),
                max_attempts=settings.candidate_attempts,
            )
            states = np.vstack([np.array(seeds), samples.states]) if seeds else samples.states
            return states, samples.attempts
        samples = sample_manifold(
            self.constraint,
            self.lower,
            self.upper,
            self.closed,
            settings.candidates,
            anchors=[self.q[self.slice]],
            space=settings.space,
            max_attempts=settings.candidate_attempts,
            # OMPL's states clamped onto the box's boundary stay out: 2-13x more draws on the
            # baton, but with them seed 7 of five half turns takes 32 segments, not the 30
            interior=True,
        )
        states = np.vstack([np.array(seeds), samples.states]) if seeds else samples.states
        return states, samples.attempts

    def rank(self, states: np.ndarray) -> list[np.ndarray]:
        """Cheapest first: the released finger's own room, then its travel (best first)."""
        keys = [(self.own_room(x), -self.travel(x)) for x in states]
        order = cmp_to_key(lambda a, b: _compare(keys[a], keys[b], self.horizon))
        return [states[k] for k in sorted(range(len(keys)), key=order, reverse=True)]

    def verify(self, q_new: np.ndarray, refined: bool) -> _Candidate | None:
        """The true rank key (look-ahead rooms of every finger, own room, travel), or None
        when the next segment would hardly move or end where no finger can be released."""
        problem = self.problem
        x = q_new[self.slice]
        own = run_to_limit(problem, self.release, x, self.motion, self.horizon, self.own_limits)
        runs = [*self.others, own]
        ahead = lookahead(problem, q_new, self.motion, self.horizon, runs, self.coupled)
        if ahead is None:
            log.debug("candidate rejected: velocity control cannot start from it")
            return None
        rooms = ahead.rooms
        if min(rooms) < MIN_ROOM * self.horizon:
            log.debug("candidate rejected: the next segment would hardly move (%s)", rooms)
            return None
        if min(rooms) < self.horizon * (1 - ROOM_TIE_RTOL):
            ends = int(np.argmin(rooms))
            closure = self.evaluator.closure(ahead.q_end, above=0.0).value
            holding = holding_check(problem, ahead.q_end, ends)
            if closure <= 0 or not holding.ok:
                log.debug(
                    "candidate rejected: at the next segment's end (rooms %s) closure %.3g, %s",
                    rooms,
                    closure,
                    holding.reason,
                )
                return None
        x = q_new[self.slice]
        # the released finger's own room: where its run found it (exact, and not cut short by
        # the coupled limits), or, when velocity control could not follow it that far, the
        # estimate from its present rates
        own_room = self.own_room(x) if own.singular else own.rooms[0]
        key = _rank_key(rooms, own_room, self.travel(x), self.horizon)
        return _Candidate(q_new, key, rooms, refined)

    def unbeatable(self, candidate: _Candidate) -> bool:
        """True when no re-engagement can rank above the candidate but by a shorter travel: each
        holding finger's room is its run to its own first limit (``others``; coupled limits
        can only shorten it), and the released finger's rooms reach the horizon (within
        ``ROOM_TIE_RTOL``)."""
        tie = ROOM_TIE_RTOL * self.horizon
        if any(run is None for run in self.others):
            return False
        keep = (i for i in range(self.problem.system.m) if i != self.release)
        held = all(
            candidate.rooms[i] >= run.rooms[0] - tie
            for i, run in zip(keep, self.others, strict=True)
        )
        own = candidate.key[-2]  # the released finger's own room (``_rank_key``)
        return held and min(candidate.rooms[self.release], own) >= self.horizon - tie

    def refine(self, q_candidate: np.ndarray) -> np.ndarray | None:
        """The candidate moved to the most room, then the shortest travel (``_refine``); None
        when a solve fails or the result is not valid."""
        q_ref = _refine(
            self.problem,
            q_candidate,
            self.q,
            self.release,
            self.T_PO,
            self.twist,
            self.horizon,
            (self.lower, self.upper),
            self.limits,
        )
        if q_ref is None:
            return None
        if not self.valid(q_ref[self.slice]):
            log.debug("refined candidate is not valid: %s", self.evaluator(q_ref).tightest)
            return None
        return q_ref

    def polished(self, q_new: np.ndarray) -> np.ndarray:
        """q_new with the released finger closed onto the object to rounding (``_polish``) and
        its ψ in [-π, π); q_new itself if that is not valid."""
        single = self.problem.system.subsystem((self.release,))
        x_new = _polish(single, q_new[self.slice], self.T_PO)
        x_new[-1] = (x_new[-1] + math.pi) % (2 * math.pi) - math.pi  # ψ in [-π, π)
        return self.full(x_new) if self.valid(x_new) else q_new


def _polish(
    single: GraspedSystem, x: np.ndarray, T_PO: np.ndarray, moving: slice = slice(None)
) -> np.ndarray:
    """Gauss-Newton with minimum-norm steps on one finger's closure onto the object at T_PO
    (``pose_compiled``): a sample's, the optimiser's or the snapping's last digits removed (a
    coordinate snapped onto its bound moves by rounding: 1e-13 m on the baton). Only the
    entries ``moving`` of x = [θ; φ] change. Stops at ``POSE_SOLVE_TOL`` or after
    ``POSE_SOLVE_ITERATIONS`` steps, keeping the best x."""
    T_vec = np.asarray(T_PO, dtype=float).ravel(order="F")
    best, best_error = x, math.inf
    for _ in range(POSE_SOLVE_ITERATIONS):
        r, J = single.pose_compiled(x, T_vec)
        error = float(np.abs(r).max())
        if error < best_error:
            best, best_error = x, error
        if error < POSE_SOLVE_TOL:
            break
        step = np.zeros_like(x)
        step[moving] = np.linalg.lstsq(J[:, moving], -r, rcond=RANK_RTOL)[0]
        x = x + step
    return best


def reengage(
    problem: Problem,
    q: np.ndarray,
    release: int,
    motion: Motion,
    horizon: float,
    evaluator: LimitEvaluator,
    deadline: float = math.inf,
) -> Reengagement | None:
    """The best valid re-engagement of finger ``release`` with the object held at q.

    Valid: every generalized joint limit of the new grasp holds (``evaluator``, the system's
    ``LimitEvaluator``, and ``Problem.solidity``); and if the next velocity segment is predicted
    to end before the horizon (progress along ``motion``), the finger that ends it can be
    released there (the others hold), so that the search can go on.

    Sampling goes in rounds (``problem.settings``: candidates and draws per round, rounds),
    more only when no sample could be verified; ``deadline`` is on the search clock
    (``planner.stopwatch.search_clock``). Returns None when no valid re-engagement was found.
    """
    search = _Reengagement(problem, q, release, motion, horizon, evaluator)
    if search.hopeless:
        log.debug("no re-engagement of finger %d: a holding finger has no room", release)
        return None
    settings = problem.settings
    chosen: list[_Candidate] = []

    refinements = [0]

    def consider(x: np.ndarray) -> bool:
        """Validate, verify and refine one sample; True when it or its refinement was
        verified. A sample that fails verification is refined too (its refinement may pass:
        the optimum is often where no sample lands), unless the released finger has no room
        to gain there; one that is unbeatable (``unbeatable``) is not: a refinement could
        only shorten its travel."""
        if not search.valid(x):
            return False
        with measure("lookahead"):
            candidate = search.verify(search.full(x), refined=False)
        if candidate is not None:
            chosen.append(candidate)
            if search.unbeatable(candidate):
                return True
        elif search.own_room(x) < MIN_ROOM * horizon:
            return False
        refinements[0] += 1
        with measure("refinement"):
            q_ref = search.refine(search.full(x))
        with measure("lookahead"):
            better = None if q_ref is None else search.verify(q_ref, refined=True)
        if better is not None:
            chosen.append(better)
        return candidate is not None or better is not None

    # the deterministic candidates are always considered: the answer must not hang on sampling
    # (each is closed onto the object already; consider validates it)
    with measure("seeds"):
        seeds = _opposite_seeds(problem, q, release, search.T_PO)
    for x in seeds:
        consider(x)
    drawn, attempts = len(chosen), 0
    for _ in range(0 if any(search.unbeatable(c) for c in chosen) else settings.rounds):
        if search_clock() > deadline:
            break
        with measure("sampling"):
            states, tries = search.draw([])
        drawn, attempts = drawn + len(states), attempts + tries
        verified, refinements[0] = 0, 0
        for x in search.rank(states):
            if verified >= settings.refined or search_clock() > deadline:
                break
            if refinements[0] >= REFINEMENTS_PER_VERIFIED * settings.refined:
                break
            verified += consider(x)
        if chosen:
            break
    if not chosen:
        return None
    best = max(chosen, key=cmp_to_key(lambda a, b: _compare(a.key, b.key, horizon)))
    best = dataclasses.replace(best, q=search.polished(best.q))
    return Reengagement(
        best.q, best.rooms, search.travel(best.q[search.slice]), drawn, attempts, best.refined
    )
