"""Hyperspace jumps (paper §3.4): which finger lets go, where it re-engages, how it gets there.

A jump releases one finger while the others hold the object still with their holding
contact type (the baton's soft fingers, §3.5), then re-engages it elsewhere:

1. **Release** (``holding_check``): the remaining fingers must immobilise the object: the
   eq. 45 rank test with the contact-maintenance rows (v_z = 0) and frictional form closure
   of their holding contacts.
2. **Re-engagement** (``reengage``): candidates are valid states of the released finger's
   closed chain onto the held object (``GraspedSystem.pose_residual``), sampled with OMPL
   (``planner.search.manifold``) under every limit of the new grasp, in four stages:

   * *draw*: OMPL samples of the manifold (and deterministic seeds: the fingertip opposite
     its present contact);
   * *rank*: every sample by a cheap estimate, the released finger's own room along the
     motion at its present rates, then its travel;
   * *verify*: the best few by looking ahead with velocity control along the goal's path:
     the progress each finger may make before one of its limits is crossed. Candidates are
     ranked by those rooms, smallest first (the room for the next segment, then for the ones
     after: a lexicographic max-min), then by the fingertip's travel;
   * *refine*: locally, so that the answer does not depend on sampling luck: the coordinate
     that limits the released finger is moved to the far edge of its patch and the travel is
     minimised on the manifold (IPOPT).

   A candidate is *unbeatable* when each holding finger keeps the room of its run to its own
   first limit and the released finger's rooms reach the horizon: only a shorter travel could
   beat it, so it is not refined, and a seed that is unbeatable ends the search before any
   sampling (the baton's jumps take no random draw).
3. **Transit** (``transit``): the free finger leaves along the contact normal, travels in
   joint space with OMPL (RRTConnect) kept clear of the object and the other fingers by FCL,
   and approaches along the new contact normal.

Rooms and horizons are in units of the goal's progress (``models.motion``: radians for a
rotation), not time: the path is the same at any speed.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache, cached_property, cmp_to_key

import casadi as ca
import numpy as np
from scipy.optimize import least_squares

from hyperjump.models import se3
from hyperjump.models.chain import JointType
from hyperjump.models.contact import contact_equations, contact_guess
from hyperjump.models.contact_types import virtual_joint_basis
from hyperjump.models.form_closure import WrenchModel, force_closure
from hyperjump.models.limits import LimitEvaluator, LimitId, LimitKind, joint_margins, patch_margins
from hyperjump.models.motion import ObjectPath
from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    BOUNDED_START_RTOL,
    CLOSURE_TOL,
    CROSSING_TOL,
    EXTENT_FLOOR,
    LIFT_TOL,
    LOOKAHEAD_ATOL,
    LOOKAHEAD_RTOL,
    LSQ_TOL,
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
from hyperjump.planner.control.events import Limit, Status, margin_limits
from hyperjump.planner.control.follow import follow
from hyperjump.planner.search.manifold import (
    BatchKernel,
    KernelConstraint,
    box_space,
    plan_generator,
    rrt_connect,
    sample_manifold,
    sample_projected,
)
from hyperjump.planner.stopwatch import measure, measured, search_clock
from hyperjump.problems import Problem

log = logging.getLogger(__name__)

#: How far the free fingertip retreats along the contact normal before it travels, and
#: stands off before it approaches (m).
LIFT_DISTANCE = 2e-3
#: A re-engagement must let the next segment run for at least this fraction of the horizon.
MIN_ROOM = 1e-3
#: Refinements a round may try for each candidate it must verify (count).
REFINEMENTS_PER_VERIFIED = 4
#: How far (m or rad) from where they are the released finger's joints are sampled.
REACH = 0.5
#: Distance checks OMPL may make for one transit (count).
TRANSIT_CHECKS = 20_000
#: A checked point of a transit keeps this much more (m) than the clearance from
#: every other body; between checks the clearance itself holds (``_ConservativeMotion``).
TRANSIT_MARGIN = 1e-4


@dataclass(frozen=True)
class Motion:
    """The object motion a jump prepares for: the goal's path from progress ``s`` on.

    Attributes
    ----------
    path
        The goal's path (``models.motion.ObjectPath``).
    s
        The progress where the jump happens.
    """

    path: ObjectPath
    s: float

    @property
    def twist(self) -> np.ndarray:
        """The body twist per unit of progress at the jump, (6,)."""
        return self.path.body_twist(self.s)

    def twist_ahead(self, s: float, q: np.ndarray) -> np.ndarray:
        """The body twist per unit of progress ``s`` after the jump, (6,) (past the path's end:
        its last twist, as if the motion went on)."""
        return self.path.body_twist(min(self.s + s, self.path.length))


@dataclass(frozen=True)
class Holding:
    """Whether the fingers that stay can hold the object while one finger jumps."""

    ok: bool
    reason: str
    rank: int
    closure_margin: float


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


def holding_check(problem: Problem, q: np.ndarray, release: int) -> Holding:
    """Can every finger but ``release`` hold the object with its holding contact type?"""
    system = problem.system
    keep = [i for i in range(system.m) if i != release]
    if not keep:
        return Holding(False, "no finger would be left to hold the object", 0, -math.inf)
    held = problem.holding_subsystem(keep)
    q_held = system.restrict(q, keep)
    rank = held.kinematic_determination(q_held)
    frames = np.array([system.object_surface.gauss_frame(q[system.phi_slice(i)][:2]) for i in keep])
    closure = force_closure(
        frames,
        WrenchModel.of(
            held.contact_types,
            problem.mu,
            problem.torsional_mu,
            characteristic_length=problem.characteristic_length,
        ),
    )
    names = ", ".join(system.fingers[i].name for i in keep)
    if not rank.determined:
        reason = (
            f"fingers {names} leave {rank.deficiency} contact-velocity direction(s) free "
            f"(eq. 45 rank {rank.rank} of {rank.n_contact_velocities})"
        )
        return Holding(False, reason, rank.rank, closure.margin)
    if not closure.is_closure:
        reason = f"fingers {names} are not in form closure (margin {closure.margin:.3g})"
        return Holding(False, reason, rank.rank, closure.margin)
    return Holding(True, "", rank.rank, closure.margin)


@dataclass(frozen=True)
class _Run:
    """Velocity control of some fingers run ahead along the motion (``_run``).

    Attributes
    ----------
    fingers
        The fingers (indices in the whole system) of the run.
    s : (k,)
        Progress at the samples.
    x : (k, n)
        The fingers' [θ; φ] at the samples (their subsystem's layout).
    rooms, limiting
        Per finger of the run: the progress before one of its limits is crossed (the run's
        end when none is), and that limit (None).
    end
        Where the run ends (the horizon, or a singularity).
    singular
        True when it ended because velocity control turned singular.
    """

    fingers: tuple[int, ...]
    s: np.ndarray
    x: np.ndarray
    rooms: tuple[float, ...]
    limiting: tuple[LimitId | None, ...]
    end: float
    singular: bool

    def at(self, s: float) -> np.ndarray:
        """The fingers' [θ; φ] at the last sample at or before progress s."""
        k = max(int(np.searchsorted(self.s, s, side="right")) - 1, 0)
        return self.x[k]


def _grid(problem: Problem, horizon: float) -> np.ndarray:
    """The look-ahead's samples of progress, the same for every run (so that runs of different
    fingers can be put together sample by sample), ``lookahead_samples`` of them."""
    return np.linspace(0.0, horizon, problem.settings.lookahead_samples)


def _run(
    problem: Problem, fingers: tuple[int, ...], x0: np.ndarray, motion: Motion, horizon: float
) -> _Run | None:
    """Run velocity control of the subsystem of ``fingers`` from x0 for ``horizon`` without
    stopping at limits, and find where each finger's limits (joints, contact patches) are
    crossed. Each finger's motion under object-velocity control depends only on the object's
    twist and its own contact (eq. 50, finger by finger), so the fingers can be run in groups.
    None when the motion cannot be followed from x0."""
    sub = problem.system.subsystem(fingers)
    traj = follow(
        sub,
        x0,
        motion.twist_ahead,
        horizon,
        samples=_grid(problem, horizon),
        rtol=LOOKAHEAD_RTOL,
        atol=LOOKAHEAD_ATOL,
    )
    end = float(traj.s[-1])
    if traj.status in (Status.SOLVER_FAILED, Status.LIMIT_AT_START) or end <= 0:
        return None
    rooms = dict.fromkeys(fingers, end)
    limiting: dict[int, LimitId | None] = dict.fromkeys(fingers)
    previous = None
    for k, (s, xk) in enumerate(zip(traj.s, traj.q, strict=True)):
        margins = joint_margins(sub, xk, fingers)
        margins += patch_margins(sub, xk, problem.fingertip_patches, problem.object_patch, fingers)
        if previous is not None:
            for m, before in zip(margins, previous, strict=True):
                if m.value < -CROSSING_TOL and before >= -CROSSING_TOL:
                    s0 = traj.s[k - 1]
                    crossing = s0 + (s - s0) * before / (before - m.value)
                    finger = m.limit.finger
                    if crossing < rooms[finger]:
                        rooms[finger], limiting[finger] = crossing, m.limit
        previous = [m.value for m in margins]
    return _Run(
        fingers,
        traj.s,
        traj.q,
        tuple(rooms[i] for i in fingers),
        tuple(limiting[i] for i in fingers),
        end,
        traj.status is Status.NOT_ACHIEVABLE,
    )


def _finger_limits(problem: Problem, finger: int) -> list[Limit]:
    """One finger's own limits (joints with a finite range, contact patches) as margins of its
    single-finger subsystem's [θ; φ], named by their ``LimitId`` in the whole system."""
    sub = problem.system.subsystem((finger,))
    index = (finger,)
    patches, object_patch = problem.fingertip_patches, problem.object_patch
    return margin_limits(
        sub,
        lambda x: [
            *joint_margins(sub, x, index),
            *patch_margins(sub, x, patches, object_patch, index),
        ],
    )


def _run_to_limit(
    problem: Problem,
    finger: int,
    x0: np.ndarray,
    motion: Motion,
    horizon: float,
    limits: Sequence[Limit],
) -> _Run | None:
    """Velocity control of one finger from x0 (its [θ; φ]) until the first of its ``limits``
    (``_finger_limits``), located exactly by an event, or the horizon: its room. None when the
    motion cannot be followed from x0."""
    sub = problem.system.subsystem((finger,))
    traj = follow(
        sub,
        x0,
        motion.twist_ahead,
        horizon,
        limits=limits,
        samples=_grid(problem, horizon),
        rtol=LOOKAHEAD_RTOL,
        atol=LOOKAHEAD_ATOL,
    )
    if traj.status in (Status.SOLVER_FAILED, Status.LIMIT_AT_START):
        return None
    end = float(traj.s[-1])
    stopped = traj.status is Status.LIMIT
    return _Run(
        (finger,),
        traj.s,
        traj.q,
        (end,),
        (traj.event_limit if stopped else None,),
        horizon if stopped else end,
        traj.status is Status.NOT_ACHIEVABLE,
    )


@dataclass(frozen=True)
class Lookahead:
    """Velocity control run ahead from a candidate configuration.

    Attributes
    ----------
    rooms : tuple of float
        Per finger, the progress before one of its limits (joints, contact patches) is
        crossed, capped at the horizon (and at a singularity of any finger).
    q_end : (n_q,)
        The configuration when the first finger's room runs out (the next segment's end).
    limiting
        Per finger, what ends its room (a ``LimitId``, or None at the end of the look-ahead).
    """

    rooms: tuple[float, ...]
    q_end: np.ndarray
    limiting: tuple[LimitId | None, ...] = ()


def lookahead(
    problem: Problem,
    q: np.ndarray,
    motion: Motion,
    horizon: float,
    runs: Sequence[_Run | None] | None = None,
    coupled: Callable[[np.ndarray, float], float] | None = None,
) -> Lookahead | None:
    """Run velocity control from q along the motion for ``horizon`` (progress) without stopping
    at limits, and find where each finger's limits are crossed. None when the motion cannot be
    followed from q, or velocity control turns singular before the first limit (a singularity
    after it only ends the look-ahead: a revolute finger's elbow straightens long after its
    limits).

    ``runs``: the look-ahead in groups of fingers (``_run``), when some are known already (a
    jump's holding fingers are the same for every candidate); default one run of every finger.
    ``coupled``: a margin of the whole grasp ((q, above) -> m or N/N, exact where at most
    ``above``, else a bound above it; form closure, solidity) checked at the samples up to the
    first finger's room: where it is crossed, every room ends there.
    A ranking estimate: looser ODE tolerances (``LOOKAHEAD_RTOL``) than a planned segment."""
    system = problem.system
    if runs is None:
        every = tuple(range(system.m))
        runs = [_run(problem, every, np.asarray(q, dtype=float), motion, horizon)]
    if any(run is None for run in runs):
        return None
    end = min(run.end for run in runs)
    rooms = [end] * system.m
    limiting: list[LimitId | None] = [None] * system.m
    for run in runs:
        for i, room, limit in zip(run.fingers, run.rooms, run.limiting, strict=True):
            if room < rooms[i]:
                rooms[i], limiting[i] = room, limit
    first = min(rooms)
    if any(run.singular and run.end <= end for run in runs) and first >= end:
        return None  # velocity control turns singular before any limit ends the next segment

    def assembled(s: float) -> np.ndarray:
        out = np.array(q, dtype=float)
        for run in runs:
            x, start = run.at(s), 0
            for i in run.fingers:
                width = system.finger_slice(i).stop - system.finger_slice(i).start
                out[system.finger_slice(i)] = x[start : start + width]
                start += width
        return out

    if coupled is not None:  # limits of the whole grasp (form closure, solidity) on the way
        s_before: float | None = None
        for s in _grid(problem, horizon):
            if s > first:
                break
            value = coupled(assembled(s), -CROSSING_TOL)  # exact only where it is crossed
            if value < -CROSSING_TOL and s_before is not None:
                before = coupled(assembled(s_before), math.inf)
                crossing = s_before + (s - s_before) * before / (before - value)
                rooms = [min(r, crossing) for r in rooms]
                first = crossing
                break
            s_before = s
    return Lookahead(tuple(rooms), assembled(first), tuple(limiting))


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
        self.own_limits = _finger_limits(problem, release)
        #: the holding fingers' look-ahead, each finger to its first limit: the same for every
        #: candidate
        with measure("lookahead"):
            self.others = [
                _run_to_limit(
                    problem,
                    i,
                    q[system.finger_slice(i)],
                    motion,
                    horizon,
                    _finger_limits(problem, i),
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
        own = _run_to_limit(problem, self.release, x, self.motion, self.horizon, self.own_limits)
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


# ---------------------------------------------------------------- transit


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


def release_order(event: LimitId | None, m: int) -> list[int]:
    """Fingers to try releasing: the fingers of the limit that ended the segment first (a
    joint's or patch's finger, a solidity pair's fingers), then the rest in order."""
    first = [] if event is None else [i for i in event.fingers if 0 <= i < m]
    if event is not None and event.kind is LimitKind.FORM_CLOSURE:
        first = []  # every finger takes part in the contact set: no preference
    return [*first, *(i for i in range(m) if i not in first)]
