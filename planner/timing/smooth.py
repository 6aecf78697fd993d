"""CasADi smoothing of one velocity-control segment subject to eq. 45 (paper §3.3).

One segment has a fixed contact set with fixed contact types. The smoother finds the
configuration path q(t) = [θ_1; φ_1; …; θ_m; φ_m] that closes the chain (eq. 35), obeys the
physical constraints of every contact (eqs. 43-45), stays inside the joint limits, the joint
velocity limits and the contact patches, starts at the given configuration, ends where asked,
and minimises the integrated squared joint acceleration.

Transcription: Hermite-Simpson direct collocation on a uniform grid of N nodes
-------------------------------------------------------------------------------
Decision variables: q_k and q̇_k at every node (all joint values *and* contact coordinates
with their rates), and the duration T when it is free. The path between two nodes is the
cubic Hermite interpolant of (q_k, q̇_k, q_{k+1}, q̇_{k+1}), so the result is C¹ and its own
interpolant is what the fine-grid re-check evaluates.

Constraints:

* closure (eq. 35), ``system.closure_residual(q_k) = 0`` at every node the bounds do not fix,
  and its derivative ``(∂r/∂q)(q_k) q̇_k = 0`` (the node velocity is tangent to the closure
  manifold, eq. 36) at every node whose q̇ the bounds do not fix;
* the physical constraints of eq. 45, ``Q~_i J~_i(φ_i) φ̇_i = 0`` for every contact, with the
  rows of its type (``constraint_rows(type, maintain_contact=False)``): v_x = v_y = 0 (rolling)
  for point contact with friction, also ω_z = 0 for a soft finger, ω_x = ω_y = ω_z = 0 for
  rigid conforming and adhesive contact. They hold at the nodes and at each interval's
  midpoint, where φ and φ̇ are the Hermite interpolant's (Hermite-Simpson). The v_z row of
  J~ (eq. 28) is identically zero (Theorem 2: a motion described by contact coordinates keeps
  contact), so a v_z row in Q~_i (the adhesive type has one) would be a zero constraint row
  and is dropped; contact is maintained by closure at the nodes;
* limits as bounds on the node values: joint limits on θ_k, joint velocity limits on θ̇_k,
  contact patches (boxes in (u, v), ``models.limits.Patch``) on u_o and u_f;
* the start q_0 fixed (bounds); the end fixed where asked: a configuration (bounds) or an
  object pose ``system.object_pose(q_{N-1}) = T_PO_end`` (6 rows); optionally a prescribed
  object motion (pose at every node and body twist at every node, the constant-rate
  references of the paper).

Constraints are not written on nodes that the bounds already fix: they would be empty rows.

Objective: ∫ ‖θ̈(t)‖² dt over the segment for the cubic Hermite interpolant of the *joint*
values θ (exact, interval by interval: (4/h)(|v0|² + v0·v1 + |v1|²) - (12/h²) Δ·(v0 + v1) +
(12/h³)|Δ|²), plus ``time_weight · T`` when the duration is free; IPOPT sees it divided by its
value at the initial guess so that its dual tolerances mean something.

Order: Hermite-Simpson is fourth order for ODEs; here the position constraint (closure) is
imposed at the nodes only, with its derivative at the nodes (index reduction), and the
nonholonomic rows at nodes and midpoints. Between nodes the cubic interpolant leaves a
closure residual of O(h⁴): on the baton 9.7e-10, 1.8e-10, 2.3e-11 for 20, 30, 50 nodes
(ratios 5.4 and 7.8 against (29/19)⁴ = 5.4 and (49/29)⁴ = 8.2). For the baton of §3.5, J~
is constant while ψ is (cylinders: M = I, Q = 0), so Q~ J~ φ̇ of the interpolant is a
quadratic in t that vanishes at the three collocation points of each interval: zero up to
rounding (1e-14). For curved surfaces with varying J~ the interpolant's eq. 45 residual is
not zero between the collocation points; its order is not measured here (no such test
system yet), every result reports it.

Degeneracy: on the baton the rolling constraints have first integrals (with ψ constant the
rows of J~ are constant, so Q~ J~ (φ(T) - φ(0)) = 0 along any rolling path). With both ends
fixed as configurations, five combinations of the collocated rows then have no free
variable left (the Jacobian loses rank 5 of 1770 at 50 nodes); IPOPT copes (its constraint
regularisation), but an end given as an object pose (``EndMode.OBJECT_POSE``) is the
better-posed problem and reaches the same optimum there.

Performance: the NLP is built symbolically once per (system, N, structure) by
``SegmentSmoother`` (or the cache of ``smoother_for``) and reused: start, end, duration,
limits and the initial guess enter as bounds, parameters ``p`` and ``x0``. IPOPT (MUMPS) runs
silenced with the exact Hessian by default (``hessian="limited-memory"`` for L-BFGS is far
slower here: 300 iterations without converging against 6, see ``benchmarks/bench_smooth.py``).
The solver's variables are scaled to order one, q / L and q̇ T / L with a per-coordinate
scale L from the guess (``SegmentSmoother.scale``): unscaled, IPOPT's dual infeasibility
stalled at 5e-8 and most solves ended "Solved_To_Acceptable_Level" or worse.

Failures are outcomes: every result carries IPOPT's ``return_status``, its iterations and
the residuals of what it returned; a failed solve is never replaced by the initial guess, and
an end that crosses a limit is reported ``INFEASIBLE``.

Conventions: SI units, radians; twists [v; ω]; the object body velocity
``v = γ1(T_PO^{-1} dT_PO/dt)`` (as ``GraspedSystem.extended_jacobian``).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import scipy.interpolate

from hyperjump.models import se3
from hyperjump.models.contact import contact_jacobian
from hyperjump.models.contact_types import VZ, constraint_rows
from hyperjump.models.limits import (
    LimitId,
    LimitKind,
    Margin,
    Patch,
    joint_margins,
    patch_margins,
)
from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    CLOSURE_TOL,
    SMOOTH_CONSTR_VIOL_TOL,
    SMOOTH_IPOPT_TOL,
    SMOOTH_MARGIN_TOL,
    SMOOTH_NODE_RESIDUAL_TOL,
    SMOOTH_WARM_START_PUSH,
)
from hyperjump.planner.plan import (
    Plan,
    PlanStatus,
    Segment,
    SegmentKind,
    SegmentPath,
    SmoothedSegment,
    Smoothing,
)
from hyperjump.planner.segments import SegmentBuilder
from hyperjump.planner.timing.interpolant import (
    SplinePath,
    cubic_hermite,
    evaluate,
    fine_times,
    interval_accelerations,
    knot_accelerations,
)
from hyperjump.planner.timing.timelaw import TimeLaw, rest_guess, timing_nlp
from hyperjump.problems import Problem

#: Sub-samples per interval for the fine-grid re-check of the interpolant.
CHECK_SAMPLES = 10


_SUCCESS = {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
_INFEASIBLE = {"Infeasible_Problem_Detected", "Restoration_Failed", "Local_Infeasibility"}


class SmoothStatus(enum.Enum):
    """Outcome of one smoothing solve."""

    SOLVED = "solved"  # IPOPT converged and the re-check passed on the nodes
    INFEASIBLE = "infeasible"  # the end cannot be reached inside the limits (or IPOPT says so)
    FAILED = "failed"  # IPOPT stopped otherwise (iterations, time, numerical trouble)


class EndMode(enum.Enum):
    """What the end of the segment must satisfy."""

    FREE = "free"  # nothing: the objective and the limits decide
    CONFIGURATION = "configuration"  # q_{N-1} = q_end (bounds)
    OBJECT_POSE = "object_pose"  # system.object_pose(q_{N-1}) = T_PO_end


@dataclass(frozen=True)
class SegmentLimits:
    """The limits the smoother imposes as bounds (and re-checks on the fine grid).

    Attributes
    ----------
    joint_limits
        Bound θ by each joint's ``lower``/``upper`` (rad or m).
    joint_velocity
        |θ̇| bound (rad/s or m/s): one number for every joint or one per joint (Σ n_i,), in
        the order of θ in q; None for none.
    joint_acceleration
        |θ̈| bound (rad/s² or m/s²), the same way; None for none.
    fingertip_patches
        Legal patch per finger name (``models.limits.Patch``, in the fingertip surface's
        coordinates); a finger without one is not bounded.
    object_patch
        Legal patch on the object for every contact; None for none (the baton's object
        contacts sit on the edge v = ±π r_o of the default box, a periodic coordinate).
    """

    joint_limits: bool = True
    joint_velocity: float | Sequence[float] | None = None
    joint_acceleration: float | Sequence[float] | None = None
    fingertip_patches: Mapping[str, Patch] | None = None
    object_patch: Patch | None = None


@dataclass(frozen=True)
class SmoothResult:
    """One smoothed segment (or the reason there is none), with its residuals.

    Attributes
    ----------
    status, success
        The outcome; ``success`` is ``status is SmoothStatus.SOLVED``.
    ipopt_status
        IPOPT's ``return_status`` (None when IPOPT did not run, e.g. an end beyond a limit).
    message
        What happened, in words (the crossed limit when infeasible).
    iterations
        IPOPT iterations.
    solve_time
        Wall time of the ``nlpsol`` call (s), without the NLP construction.
    times : shape (N,)
        Node times (s), from the start time of the given path.
    q : shape (N, n_q)
        The node configurations [θ_1; φ_1; …] (IPOPT's last iterate when it failed).
    qdot : shape (N, n_q)
        Their rates.
    theta_dot : shape (N, Σ n_i)
        The joint velocities θ̇ at the nodes (m/s or rad/s).
    cost
        ∫ ‖θ̈‖² dt of the interpolant (m²/s³ or rad²/s³), without the time term.
    effort
        The objective's effort term ∫ Σ_j w_j θ̈_j² dt (the ``acceleration_weights`` w_j).
    theta_ddot : shape (N, Σ n_i)
        The interpolant's joint accelerations at the nodes (left limits,
        ``planner.timing.interpolant``).
    max_closure_residual, max_eq45_residual
        Largest entry of the closure residual (m or rad) and of Q~ J~ φ̇ (m/s or rad/s) on the
        fine grid (``CHECK_SAMPLES`` per interval of the Hermite interpolant).
    node_closure_residual, node_eq45_residual
        The same on the nodes (closure) and the nodes and midpoints (eq. 45).
    min_margin
        The smallest limit margin on the fine grid (in the unit of ``tightest``); +inf when no
        limit is imposed.
    tightest
        The limit of ``min_margin``, or None.
    lam_x, lam_g
        IPOPT's multipliers, for warm starts.
    """

    status: SmoothStatus
    ipopt_status: str | None
    message: str
    iterations: int
    solve_time: float
    times: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    theta_dot: np.ndarray
    cost: float
    effort: float
    theta_ddot: np.ndarray
    max_closure_residual: float
    max_eq45_residual: float
    node_closure_residual: float
    node_eq45_residual: float
    min_margin: float
    tightest: Margin | None
    lam_x: np.ndarray | None = field(default=None, repr=False)
    lam_g: np.ndarray | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        """True when the segment was solved and re-checked."""
        return self.status is SmoothStatus.SOLVED

    @property
    def duration(self) -> float:
        """T = times[-1] - times[0] (s)."""
        return float(self.times[-1] - self.times[0])


@dataclass(frozen=True)
class SegmentCheck:
    """The re-check of a smoother's nodes outside the optimiser (``SegmentSmoother.check``).

    Attributes
    ----------
    max_closure_residual, max_eq45_residual
        Largest entry of the closure residual (eq. 35; m or rad) and of Q~ J~ φ̇ (eq. 45; m/s
        or rad/s) on the fine grid of the Hermite interpolant.
    node_closure_residual, node_eq45_residual
        The same on the nodes (closure) and on the nodes and midpoints (eq. 45).
    min_margin
        The smallest imposed limit margin on the fine grid (the unit of ``tightest``); +inf
        when no limit is imposed.
    tightest
        The limit of ``min_margin``, or None.
    why
        What fails on the nodes, in words ("" when nothing does).
    """

    max_closure_residual: float
    max_eq45_residual: float
    node_closure_residual: float
    node_eq45_residual: float
    min_margin: float
    tightest: Margin | None
    why: str

    @property
    def ok(self) -> bool:
        """True when the node residuals are within ``SMOOTH_NODE_RESIDUAL_TOL`` and no limit is
        crossed on the nodes."""
        return not self.why


@dataclass(frozen=True)
class _Symbols:
    """The expressions of the collocation NLP (``SegmentSmoother._build_nlp``), built once.

    T (s), cost_ref and the scales L (n_q,), v_scale, a_scale and w_sqrt (n_θ,) from x and p;
    the node values Q and rates D (n_q, N); the interval length h (s); the intervals' start
    and end values and rates Qa, Qb, Da, Db (n_q, N - 1); the joints' increments delta and
    their rates at both ends v0, v1 (n_θ, N - 1).
    """

    T: ca.MX
    cost_ref: ca.MX
    L: ca.MX
    v_scale: ca.MX
    a_scale: ca.MX
    w_sqrt: ca.MX
    Q: ca.MX
    D: ca.MX
    h: ca.MX
    Qa: ca.MX
    Qb: ca.MX
    Da: ca.MX
    Db: ca.MX
    delta: ca.MX
    v0: ca.MX
    v1: ca.MX


@dataclass(frozen=True)
class _Guess:
    """The checked guess of ``SegmentSmoother.solve``: times (M,) in s, q (M, n_q), its
    duration ``T_guess`` (s), the duration the solve starts from ``T`` (s) and, with a free
    duration, its bounds (s)."""

    times: np.ndarray
    q: np.ndarray
    T_guess: float
    T: float
    T_bounds: tuple[float, float] | None


@dataclass
class _NodeGuess:
    """The initial guess on the nodes: node fractions s (N,) in [0, 1], Q0 and D0 (N, n_q)."""

    s_nodes: np.ndarray
    Q0: np.ndarray
    D0: np.ndarray


@dataclass(frozen=True)
class _NodeBounds:
    """Bounds of one solve, unscaled: the limits' bounds lbq, ubq (n_q,); the node bounds
    LBQ, UBQ, LBD, UBD (N, n_q) (fixed nodes have equal bounds); the parameter vector p; the
    per-joint velocity and acceleration limits (Σ n_i,) or None."""

    lbq: np.ndarray
    ubq: np.ndarray
    LBQ: np.ndarray
    UBQ: np.ndarray
    LBD: np.ndarray
    UBD: np.ndarray
    p: np.ndarray
    v_max: np.ndarray | None
    a_max: np.ndarray | None


@dataclass(frozen=True)
class _Scaled:
    """The solver's arguments (x0, p, lbx, ubx, lbg, ubg and warm-start multipliers) in its
    scaled variables q / L and q̇ T_ref / L; L (n_q,) and T_ref (s)."""

    args: dict[str, object]
    L: np.ndarray
    T_ref: float


@dataclass(frozen=True)
class _Run:
    """One IPOPT call: the scaled solution x and multipliers, IPOPT's status and iterations,
    and the call's wall time (s)."""

    x: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    ipopt_status: str
    iterations: int
    solve_time: float


def _classify(ipopt_status: str, check: SegmentCheck) -> tuple[SmoothStatus, str]:
    """The outcome of a solve from IPOPT's status and the re-check of its nodes."""
    if ipopt_status in _SUCCESS and check.ok:
        return SmoothStatus.SOLVED, "solved"
    if ipopt_status in _INFEASIBLE:
        message = f"IPOPT: {ipopt_status} (no segment inside the limits reaches the end)"
        return SmoothStatus.INFEASIBLE, message
    if ipopt_status in _SUCCESS:
        return SmoothStatus.FAILED, f"IPOPT converged but {check.why}"
    return SmoothStatus.FAILED, f"IPOPT: {ipopt_status}"


# ---------------------------------------------------------------------------- helpers
def physical_rows(system: GraspedSystem, i: int) -> np.ndarray:
    """Q~_i of eq. 43 for contact i without any v_z row, shape (k_i, 6).

    ``constraint_rows(type, maintain_contact=False)``; the adhesive type's v_z row is dropped
    because the v_z row of J~ is identically zero (Theorem 2).
    """
    rows = constraint_rows(system.contact_types[i], maintain_contact=False)
    return rows[rows[:, VZ] == 0]


def hermite(
    q0: np.ndarray, d0: np.ndarray, q1: np.ndarray, d1: np.ndarray, h: float, s: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The cubic Hermite interpolant and its derivative at local fractions s ∈ [0, 1].

    q0, d0, q1, d1 have shape (n,) (values and rates at both ends); returns (len(s), n) twice
    (``planner.timing.interpolant.cubic_hermite`` without the acceleration).
    """
    value, rate, _ = cubic_hermite(q0, d0, q1, d1, h, s)
    return value, rate


def _hermite_cost(delta, v0, v1, h):
    """∫_0^h ‖p''‖² dt of the cubic Hermite p (columns are intervals); works on CasADi/numpy."""
    if isinstance(delta, np.ndarray):
        dot = lambda a, b: float(np.sum(a * b))  # noqa: E731
    else:
        dot = lambda a, b: ca.sum1(ca.sum2(a * b))  # noqa: E731
    return (
        4 / h * (dot(v0, v0) + dot(v0, v1) + dot(v1, v1))
        - 12 / h**2 * (dot(delta, v0) + dot(delta, v1))
        + 12 / h**3 * dot(delta, delta)
    )


def acceleration_cost(times: np.ndarray, theta: np.ndarray, theta_dot: np.ndarray) -> float:
    """∫ ‖θ̈‖² dt of the cubic Hermite interpolant of nodes (times (N,), θ and θ̇ (N, n)).

    The smoother's objective, for comparing any path sampled with its velocities.
    """
    h = np.diff(np.asarray(times, dtype=float))
    theta, theta_dot = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
    return float(
        sum(
            _hermite_cost(theta[k + 1] - theta[k], theta_dot[k], theta_dot[k + 1], h[k])
            for k in range(len(h))
        )
    )


def _pose_vector(T: np.ndarray) -> np.ndarray:
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"T_PO: expected shape (4, 4), got {T.shape}")
    return np.r_[T[:3, :3].ravel(order="F"), T[:3, 3]]


# ---------------------------------------------------------------------------- the NLP
class SegmentSmoother:
    """The collocation NLP of one segment, built once for (system, N, structure), reusable.

    Parameters
    ----------
    system
        The grasped system with the segment's contact set and contact types.
    n_nodes
        N ≥ 3, the number of nodes (N - 1 intervals of equal length).
    end
        What the end must satisfy (``EndMode``).
    object_path
        Also constrain the object's pose (every node) and body twist (every node) to a given
        motion (``solve(object_path=...)``): with it the segment has no freedom left.
    free_duration
        Make T a decision variable (``solve(duration_bounds=...)`` then required).
    start_at_rest, end_at_rest
        Fix q̇ = 0 at the first / last node.
    hessian
        ``"exact"`` or ``"limited-memory"`` (IPOPT's L-BFGS).
    max_iter
        IPOPT's iteration limit.
    ipopt_options
        Extra IPOPT options (``{"tol": ...}``; "ipopt." is added).
    expand
        Expand the NLP to CasADi SX before IPOPT runs: construction ~1-2 s for 50 nodes,
        each solve ~3x faster than the MX graph (construction ~0.2 s).
    """

    def __init__(
        self,
        system: GraspedSystem,
        n_nodes: int,
        end: EndMode | str = EndMode.CONFIGURATION,
        object_path: bool = False,
        free_duration: bool = False,
        start_at_rest: bool = False,
        end_at_rest: bool = False,
        hessian: str = "exact",
        max_iter: int = 300,
        ipopt_options: Mapping[str, object] | None = None,
        expand: bool = True,
    ) -> None:
        if not isinstance(system, GraspedSystem):
            raise ValueError(f"system: expected a GraspedSystem, got {type(system).__name__}")
        if int(n_nodes) != n_nodes or n_nodes < 3:
            raise ValueError(f"n_nodes: expected an integer >= 3, got {n_nodes!r}")
        if hessian not in ("exact", "limited-memory"):
            raise ValueError(f"hessian: expected 'exact' or 'limited-memory', got {hessian!r}")
        self.system = system
        self.n_nodes = int(n_nodes)
        self.end = EndMode(end)
        self.object_path = bool(object_path)
        self.free_duration = bool(free_duration)
        self.start_at_rest, self.end_at_rest = bool(start_at_rest), bool(end_at_rest)
        self.hessian = hessian
        self._expand = bool(expand)
        self.theta_index = system.theta_index
        self.n_theta = len(self.theta_index)
        #: The coordinates whose bounds hold on the whole interpolant (Bézier coefficients):
        #: every joint, and u_o, u_f of every contact (the patches); ψ is not bounded.
        self.hull_index = np.sort(
            np.r_[
                self.theta_index,
                np.concatenate(
                    [np.arange(system.n_q)[system.phi_slice(i)][:4] for i in range(system.m)]
                ),
            ]
        )
        t0 = time.perf_counter()
        self._build_functions()
        self._build_nlp(max_iter, dict(ipopt_options or {}))
        self.build_time = time.perf_counter() - t0

    # ------------------------------------------------------------------ per-node functions
    def _build_functions(self) -> None:
        system = self.system
        n_q = system.n_q
        q = ca.SX.sym("q", n_q)
        qd = ca.SX.sym("qd", n_q)
        r = system.closure_residual(q)
        phys = []
        for i, finger in enumerate(system.fingers):
            rows = physical_rows(system, i)
            if rows.shape[0] == 0:
                continue
            phi = system.phi_slice(i)
            J_tilde = contact_jacobian(system.object_surface, finger.tip, q[phi])
            phys.append(ca.mtimes(ca.DM(rows), ca.mtimes(J_tilde, qd[phi])))
        phys_expr = ca.vertcat(*phys) if phys else ca.SX.zeros(0, 1)
        self.n_closure = int(r.numel())
        self.n_phys = int(phys_expr.numel())
        self.f_closure = ca.Function("closure", [q], [r])
        self.f_closure_rate = ca.Function("closure_rate", [q, qd], [ca.jtimes(r, q, qd)])
        self.f_phys = ca.Function("eq45", [q, qd], [phys_expr])
        self.f_check = ca.Function("check", [q, qd], [r, phys_expr])
        pose = ca.SX.sym("T_ref", 12)
        T_ref = se3.transform(ca.reshape(pose[:9], 3, 3), pose[9:])
        E = ca.mtimes(se3.inverse(T_ref), system.object_pose(q))
        self.f_pose = ca.Function(
            "pose_error", [q, pose], [ca.vertcat(E[:3, 3], se3.vee(E[:3, :3]))]
        )
        f1 = system.finger_slice(0)
        twist = ca.mtimes(system.extended_jacobian(q, 0), qd[f1])
        self.f_twist = ca.Function("object_twist", [q, qd], [twist])

    def _build_nlp(self, max_iter: int, extra: dict) -> None:
        """The collocation NLP (module docstring) and its IPOPT solver: x = [q / L at the
        nodes, q̇ T_ref / L at the nodes, T if free], p as laid out by ``_parameter_layout``.

        Every expression is built once and shared by the constraints and the objective
        (``_Symbols``): the expanded graph, and so IPOPT's iterates, depend on it.
        """
        N, n_q = self.n_nodes, self.system.n_q
        nx = 2 * n_q * N + (1 if self.free_duration else 0)
        x = ca.MX.sym("x", nx)
        n_p = self._parameter_layout()
        p = ca.MX.sym("p", n_p)
        sym = self._symbols(x, p)
        q_fixed = [True] + [False] * (N - 2) + [self.end is EndMode.CONFIGURATION]
        d_fixed = [self.start_at_rest] + [False] * (N - 2) + [self.end_at_rest]
        g: list[ca.MX] = []
        self._g_names = []
        self._add_equalities(g, sym, p, q_fixed, d_fixed)
        self.n_equalities = int(sum(n for _, n in self._g_names))
        self._add_hulls(g, sym)
        effort = _hermite_cost(
            ca.repmat(sym.w_sqrt, 1, N - 1) * sym.delta,
            ca.repmat(sym.w_sqrt, 1, N - 1) * sym.v0,
            ca.repmat(sym.w_sqrt, 1, N - 1) * sym.v1,
            sym.h,
        )
        objective = effort
        if self.free_duration:
            # the time term's weight rides in p[0] (unused as T when the duration is free)
            objective = effort + p[0] * sym.T
        self.f_cost = ca.Function("cost", [x, p], [effort])
        self.n_g = int(sum(n for _, n in self._g_names))
        nlp = {"x": x, "p": p, "f": objective / sym.cost_ref, "g": ca.vertcat(*g)}
        options = self._solver_options(max_iter, extra)
        self.solver = ca.nlpsol("smooth", "ipopt", nlp, options)
        self._nlp, self._options = nlp, options
        self._warm_solver: ca.Function | None = None
        #: The arguments (x0, p, lbx, ubx, lbg, ubg) of the last solver call, in the solver's
        #: scaled variables: for baselines (``benchmarks/bench_smooth.py``) and debugging.
        self.last_arguments: dict[str, object] = {}
        self._q_fixed, self._d_fixed = q_fixed, d_fixed
        self.n_x, self.n_p = nx, n_p

    def _parameter_layout(self) -> int:
        """Set the offsets of p's blocks; returns its length.

        p = [T (or the time weight), cost_ref, T_ref, L (n_q), T_PO_end (12), velocity scale
        (n_θ), acceleration scale (n_θ), √ effort weights (n_θ), object poses (12 N), object
        twists (6 N)].
        """
        n_q, n_th = self.system.n_q, self.n_theta
        self._p_L = 3
        self._p_end = 3 + n_q
        self._p_vel = self._p_end + 12
        self._p_acc = self._p_vel + n_th
        self._p_weight = self._p_acc + n_th
        self._p_path = self._p_weight + n_th
        return self._p_path + (18 * self.n_nodes if self.object_path else 0)

    def _symbols(self, x: ca.MX, p: ca.MX) -> _Symbols:
        """The NLP's expressions of x and p (``_Symbols``)."""
        N, n_q = self.n_nodes, self.system.n_q
        T = x[-1] if self.free_duration else p[0]
        cost_ref, T_ref, L = p[1], p[2], p[self._p_L : self._p_end]
        v_scale = p[self._p_vel : self._p_acc]
        a_scale = p[self._p_acc : self._p_weight]
        w_sqrt = p[self._p_weight : self._p_path]
        # the solver sees q / L and q̇ T_ref / L (numbers of order one)
        Q = L * ca.reshape(x[: n_q * N], n_q, N)
        D = L / T_ref * ca.reshape(x[n_q * N : 2 * n_q * N], n_q, N)
        h = T / (N - 1)
        Qa, Qb, Da, Db = Q[:, :-1], Q[:, 1:], D[:, :-1], D[:, 1:]
        theta = self.theta_index.tolist()
        Th, Vh = Q[theta, :], D[theta, :]
        delta, v0, v1 = Th[:, 1:] - Th[:, :-1], Vh[:, :-1], Vh[:, 1:]
        return _Symbols(
            T=T,
            cost_ref=cost_ref,
            L=L,
            v_scale=v_scale,
            a_scale=a_scale,
            w_sqrt=w_sqrt,
            Q=Q,
            D=D,
            h=h,
            Qa=Qa,
            Qb=Qb,
            Da=Da,
            Db=Db,
            delta=delta,
            v0=v0,
            v1=v1,
        )

    def _add(self, g: list[ca.MX], name: str, value: ca.SX | ca.MX) -> None:
        """Append the constraint rows ``value`` named ``name`` (none when it is empty)."""
        if value.numel():
            g.append(ca.vec(value))
            self._g_names.append((name, int(value.numel())))

    def _add_equalities(
        self,
        g: list[ca.MX],
        sym: _Symbols,
        p: ca.MX,
        q_fixed: list[bool],
        d_fixed: list[bool],
    ) -> None:
        """Closure (eq. 35) and its rate (eq. 36) on the nodes the bounds do not fix, eq. 45
        on the nodes and midpoints (Hermite-Simpson), the end pose and the object path."""
        N = self.n_nodes
        Q, D, h = sym.Q, sym.D, sym.h
        q_free = [k for k in range(N) if not q_fixed[k]]
        d_free = [k for k in range(N) if not (q_fixed[k] and d_fixed[k])]
        add = lambda name, value: self._add(g, name, value)  # noqa: E731
        add("closure", self.f_closure.map(len(q_free))(Q[:, q_free]))
        add("closure_rate", self.f_closure_rate.map(len(d_free))(Q[:, d_free], D[:, d_free]))
        add("eq45_node", self.f_phys.map(len(d_free))(Q[:, d_free], D[:, d_free]))
        Qa, Qb, Da, Db = sym.Qa, sym.Qb, sym.Da, sym.Db
        Qm = 0.5 * (Qa + Qb) + h / 8 * (Da - Db)
        Dm = 1.5 / h * (Qb - Qa) - 0.25 * (Da + Db)
        add("eq45_mid", self.f_phys.map(N - 1)(Qm, Dm))
        if self.end is EndMode.OBJECT_POSE:
            add("end_pose", self.f_pose(Q[:, N - 1], p[self._p_end : self._p_vel]))
        if self.object_path:
            poses = ca.reshape(p[self._p_path : self._p_path + 12 * N], 12, N)
            twists = ca.reshape(p[self._p_path + 12 * N :], 6, N)
            add("object_pose", self.f_pose.map(len(q_free))(Q[:, q_free], poses[:, q_free]))
            add(
                "object_twist",
                self.f_twist.map(len(d_free))(Q[:, d_free], D[:, d_free]) - twists[:, d_free],
            )

    def _add_hulls(self, g: list[ca.MX], sym: _Symbols) -> None:
        """The limits on the whole interpolant, through Bernstein (Bézier) coefficients: a
        polynomial on [0, 1] lies between the smallest and largest of its coefficients.

        The rows are divided by the velocity and acceleration limits and by L, so that their
        bounds (``_g_bounds``) are ±1 and the patches' and joint limits' bounds over L.
        """
        N, h = self.n_nodes, sym.h
        delta, v0, v1 = sym.delta, sym.v0, sym.v1
        # the rate is a quadratic with coefficients v0, c, v1 (c = 3Δ/h - v0 - v1); split at
        # the middle (de Casteljau) its coefficients are v0, (v0 + c)/2, v(1/2), (c + v1)/2, v1
        # (the ends are node bounds)
        c = 3 * delta / h - v0 - v1
        rate_hull = ca.horzcat(0.5 * (v0 + c), 0.25 * (v0 + 2 * c + v1), 0.5 * (c + v1))
        self._add(g, "velocity_hull", rate_hull / ca.repmat(sym.v_scale, 1, 3 * (N - 1)))
        # the acceleration is linear in each interval: its ends bound it
        a_start = (6 * delta / h - 4 * v0 - 2 * v1) / h
        a_end = (-6 * delta / h + 2 * v0 + 4 * v1) / h
        accelerations = ca.horzcat(a_start, a_end) / ca.repmat(sym.a_scale, 1, 2 * (N - 1))
        self._add(g, "acceleration", accelerations)
        # the values: cubic Bézier coefficients q_k, q_k + h q̇_k / 3, q_k+1 - h q̇_k+1 / 3, q_k+1
        hull = self.hull_index.tolist()
        Qa, Qb, Da, Db = sym.Qa, sym.Qb, sym.Da, sym.Db
        inner = ca.horzcat(Qa[hull, :] + h / 3 * Da[hull, :], Qb[hull, :] - h / 3 * Db[hull, :])
        self._add(g, "position_hull", inner / ca.repmat(sym.L[hull], 1, 2 * (N - 1)))

    def _solver_options(self, max_iter: int, extra: dict) -> dict[str, object]:
        """CasADi's and IPOPT's options (``extra`` are IPOPT options without "ipopt.")."""
        options: dict[str, object] = {
            "expand": self._expand,
            "print_time": False,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "ipopt.linear_solver": "mumps",
            "ipopt.tol": SMOOTH_IPOPT_TOL,
            "ipopt.mu_strategy": "adaptive",
            "ipopt.constr_viol_tol": SMOOTH_CONSTR_VIOL_TOL,
            "ipopt.max_iter": int(max_iter),
            "ipopt.hessian_approximation": self.hessian,
            # the limits are met by the returned iterate itself, not by a relaxed bound
            "ipopt.bound_relax_factor": 0.0,
        }
        options.update({f"ipopt.{k}": v for k, v in extra.items()})
        return options

    def _g_bounds(
        self,
        lbq: np.ndarray,
        ubq: np.ndarray,
        L: np.ndarray,
        v_max: np.ndarray | None,
        a_max: np.ndarray | None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg: zero for the equalities, the limits for the interpolant's rows."""
        N = self.n_nodes
        n_th = self.n_theta
        lower, upper = [], []
        for name, n in self._g_names:
            if name == "velocity_hull":
                bound = np.full(n_th, np.inf) if v_max is None else np.ones(n_th)
                lower.append(np.tile(-bound, 3 * (N - 1)))
                upper.append(np.tile(bound, 3 * (N - 1)))
            elif name == "acceleration":
                bound = np.full(n_th, np.inf) if a_max is None else np.ones(n_th)
                lower.append(np.tile(-bound, 2 * (N - 1)))
                upper.append(np.tile(bound, 2 * (N - 1)))
            elif name == "position_hull":
                hull = self.hull_index
                lower.append(np.tile(lbq[hull] / L[hull], 2 * (N - 1)))
                upper.append(np.tile(ubq[hull] / L[hull], 2 * (N - 1)))
            else:
                lower.append(np.zeros(n))
                upper.append(np.zeros(n))
        return np.concatenate(lower), np.concatenate(upper)

    # ------------------------------------------------------------------ solve
    def solve(
        self,
        times: Sequence[float] | np.ndarray,
        q: Sequence[Sequence[float]] | np.ndarray,
        *,
        qdot: np.ndarray | None = None,
        q_end: np.ndarray | None = None,
        T_PO_end: np.ndarray | None = None,
        duration: float | None = None,
        duration_bounds: tuple[float, float] | None = None,
        time_weight: float = 0.0,
        limits: SegmentLimits | None = None,
        object_path: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = None,
        warm_start: SmoothResult | None = None,
        acceleration_weights: Sequence[float] | np.ndarray | None = None,
    ) -> SmoothResult:
        """Smooth the segment whose initial guess is the path (times, q).

        Parameters
        ----------
        times : shape (M,)
            Increasing sample times of the guess (s), M ≥ 2; the segment starts at times[0].
        q : shape (M, n_q)
            The guess; q[0] is the start (it must close the chain), resampled to the nodes.
        qdot : shape (M, n_q), optional
            Rates of the guess; by default the derivative of a cubic spline through q.
        q_end : shape (n_q,), optional
            The end configuration (``EndMode.CONFIGURATION``); default q[-1].
        T_PO_end : shape (4, 4), optional
            The end object pose (``EndMode.OBJECT_POSE``); default the object pose at q[-1].
        duration
            T (s) for a fixed duration; default times[-1] - times[0]. With a free duration,
            the guess's duration (clipped into the bounds).
        duration_bounds
            (T_min, T_max) in s, required with a free duration.
        time_weight
            Cost per second of duration added to the effort ∫ Σ_j w_j θ̈_j² dt (free duration
            only); with 0 the optimum lies at T_max.
        limits
            What to bound (``SegmentLimits``); default the joint limits only.
        object_path
            With ``object_path=True`` at construction: t ↦ (T_PO (4, 4), object body twist
            (6,)) at local time t ∈ [0, T].
        warm_start
            A previous result of this smoother: its nodes and multipliers start IPOPT.
        acceleration_weights : shape (Σ n_i,), optional
            w_j, the weight of joint j's squared acceleration in the effort (default 1 each;
            ``smooth_plan`` uses 1 / a_j², a_j the joint's acceleration limit).

        Returns
        -------
        SmoothResult
        """
        limits = limits or SegmentLimits()
        guess = self._checked_guess(times, q, duration, duration_bounds, object_path)
        nodes = self._node_guess(guess, qdot)
        bounds = self._node_bounds(guess, limits, time_weight, acceleration_weights)
        if self.end is EndMode.CONFIGURATION:
            crossed = self._fix_end_configuration(guess, nodes, bounds, q_end)
            if crossed:
                return self._not_run(
                    self.n_nodes,
                    guess.T,
                    guess.times[0],
                    nodes.Q0,
                    nodes.D0,
                    f"the end configuration crosses {crossed}",
                )
        elif self.end is EndMode.OBJECT_POSE:
            T_end = self.system.object_pose(guess.q[-1]) if T_PO_end is None else T_PO_end
            bounds.p[self._p_end : self._p_vel] = _pose_vector(T_end)
        self._fix_rest(nodes, bounds)
        if self.object_path:
            self._fill_object_path(nodes.s_nodes * guess.T, bounds.p, object_path)  # type: ignore[arg-type]
        T = self._apply_warm_start(guess, nodes, bounds, warm_start)
        scaled = self._scaled_arguments(guess, nodes, bounds, T, time_weight, warm_start)
        self.last_arguments = scaled.args
        run = self._run(scaled.args, warm_start)
        return self._result(guess, bounds, scaled, run, T, limits)

    # ------------------------------------------------------------------ solve: stages
    def _checked_guess(
        self,
        times: Sequence[float] | np.ndarray,
        q: Sequence[Sequence[float]] | np.ndarray,
        duration: float | None,
        duration_bounds: tuple[float, float] | None,
        object_path: Callable[[float], tuple[np.ndarray, np.ndarray]] | None,
    ) -> _Guess:
        """The guess's arrays, checked, and the duration the solve starts from (s)."""
        n_q = self.system.n_q
        times = np.asarray(times, dtype=float).ravel()
        q = np.asarray(q, dtype=float)
        if times.size < 2 or q.shape != (times.size, n_q):
            raise ValueError(
                f"times, q: expected shapes (M,) and (M, {n_q}) with M >= 2, "
                f"got {times.shape} and {q.shape}"
            )
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(q))):
            raise ValueError("times, q: expected finite values")
        if np.any(np.diff(times) <= 0):
            raise ValueError("times: expected strictly increasing values")
        T_guess = float(times[-1] - times[0])
        T_bounds = None
        if self.free_duration:
            if duration_bounds is None:
                raise ValueError("duration_bounds: required with a free duration")
            T_lo, T_hi = (float(v) for v in duration_bounds)
            if not 0 < T_lo <= T_hi < math.inf:
                raise ValueError(f"duration_bounds: expected 0 < lo <= hi, got {duration_bounds}")
            T = min(max(duration if duration is not None else T_guess, T_lo), T_hi)
            T_bounds = (T_lo, T_hi)
        else:
            T = float(duration) if duration is not None else T_guess
            if not T > 0:
                raise ValueError(f"duration: expected > 0, got {T}")
        if self.object_path and object_path is None:
            raise ValueError("object_path: required by a smoother built with object_path=True")
        return _Guess(times=times, q=q, T_guess=T_guess, T=T, T_bounds=T_bounds)

    def _node_guess(self, guess: _Guess, qdot: np.ndarray | None) -> _NodeGuess:
        """The guess resampled to the N nodes (a cubic spline in the time fraction); the
        start must close the chain (eq. 35)."""
        times, q, T = guess.times, guess.q, guess.T
        s_guess = (times - times[0]) / guess.T_guess
        s_nodes = np.linspace(0.0, 1.0, self.n_nodes)
        spline = scipy.interpolate.make_interp_spline(s_guess, q, k=min(3, times.size - 1))
        Q0 = spline(s_nodes)
        if qdot is None:
            D0 = spline.derivative()(s_nodes) / T
        else:
            qdot = np.asarray(qdot, dtype=float)
            if qdot.shape != q.shape:
                raise ValueError(f"qdot: expected shape {q.shape}, got {qdot.shape}")
            D0 = scipy.interpolate.make_interp_spline(s_guess, qdot, k=min(3, times.size - 1))(
                s_nodes
            ) * (guess.T_guess / T)
        Q0[0] = q[0]
        start_residual = float(np.abs(self.system.closure_residual(q[0])).max(initial=0.0))
        if start_residual > CLOSURE_TOL:
            raise ValueError(
                f"q[0]: the start does not close the chain (residual {start_residual:.3g} m or "
                f"rad > {CLOSURE_TOL:g})"
            )
        return _NodeGuess(s_nodes=s_nodes, Q0=Q0, D0=D0)

    def _node_bounds(
        self,
        guess: _Guess,
        limits: SegmentLimits,
        time_weight: float,
        acceleration_weights: Sequence[float] | np.ndarray | None,
    ) -> _NodeBounds:
        """The limits as bounds on every node, the start fixed, and the parameters p."""
        N = self.n_nodes
        lbq, ubq = self._q_bounds(limits)
        lbd, ubd = self._qdot_bounds(limits)
        LBQ, UBQ = np.tile(lbq, (N, 1)), np.tile(ubq, (N, 1))
        LBD, UBD = np.tile(lbd, (N, 1)), np.tile(ubd, (N, 1))
        LBQ[0] = UBQ[0] = guess.q[0]
        p = np.zeros(self.n_p)
        p[0] = time_weight if self.free_duration else guess.T
        v_max = self._per_joint(limits.joint_velocity, "joint_velocity")
        a_max = self._per_joint(limits.joint_acceleration, "joint_acceleration")
        p[self._p_vel : self._p_acc] = 1.0 if v_max is None else v_max
        p[self._p_acc : self._p_weight] = 1.0 if a_max is None else a_max
        weights = self._per_joint(
            1.0 if acceleration_weights is None else acceleration_weights, "acceleration_weights"
        )
        p[self._p_weight : self._p_path] = np.sqrt(weights)
        return _NodeBounds(
            lbq=lbq, ubq=ubq, LBQ=LBQ, UBQ=UBQ, LBD=LBD, UBD=UBD, p=p, v_max=v_max, a_max=a_max
        )

    def _fix_end_configuration(
        self, guess: _Guess, nodes: _NodeGuess, bounds: _NodeBounds, q_end: np.ndarray | None
    ) -> str:
        """Fix the last node at q_end (default the guess's end); the crossed limit, if the end
        lies beyond one ("" otherwise, and then the node is fixed)."""
        n_q = self.system.n_q
        q_end = guess.q[-1] if q_end is None else np.asarray(q_end, dtype=float).ravel()
        if q_end.shape != (n_q,):
            raise ValueError(f"q_end: expected shape ({n_q},), got {q_end.shape}")
        end_residual = float(np.abs(self.system.closure_residual(q_end)).max(initial=0.0))
        if end_residual > CLOSURE_TOL:
            raise ValueError(
                f"q_end: does not close the chain (residual {end_residual:.3g} m or rad)"
            )
        crossed = self._crossed(q_end, bounds.lbq, bounds.ubq)
        if not crossed:
            bounds.LBQ[-1] = bounds.UBQ[-1] = nodes.Q0[-1] = q_end
        return crossed

    def _fix_rest(self, nodes: _NodeGuess, bounds: _NodeBounds) -> None:
        """q̇ = 0 at the first / last node when the segment starts / ends at rest."""
        if self.start_at_rest:
            bounds.LBD[0] = bounds.UBD[0] = nodes.D0[0] = 0.0
        if self.end_at_rest:
            bounds.LBD[-1] = bounds.UBD[-1] = nodes.D0[-1] = 0.0

    def _fill_object_path(
        self,
        local: np.ndarray,
        p: np.ndarray,
        object_path: Callable[[float], tuple[np.ndarray, np.ndarray]],
    ) -> None:
        """The object's pose (12 per node) and body twist (6 per node) at the local node
        times ``local`` (N,) (s) into the parameters p."""
        N = self.n_nodes
        motion = [object_path(float(t)) for t in local]
        p[self._p_path : self._p_path + 12 * N] = np.concatenate(
            [_pose_vector(Tk) for Tk, _ in motion]
        )
        p[self._p_path + 12 * N :] = np.concatenate(
            [np.asarray(v, dtype=float).reshape(6) for _, v in motion]
        )

    def _apply_warm_start(
        self,
        guess: _Guess,
        nodes: _NodeGuess,
        bounds: _NodeBounds,
        warm_start: SmoothResult | None,
    ) -> float:
        """Start from a previous result's nodes (the fixed ends kept); the duration (s) the
        solve starts from."""
        if warm_start is None:
            return guess.T
        nodes.Q0, nodes.D0 = warm_start.q.copy(), warm_start.qdot.copy()
        nodes.Q0[0] = bounds.LBQ[0]
        if self.end is EndMode.CONFIGURATION:
            nodes.Q0[-1] = bounds.LBQ[-1]
        if self.free_duration:
            T_lo, T_hi = guess.T_bounds  # type: ignore[misc]
            return min(max(warm_start.duration, T_lo), T_hi)
        return guess.T

    def _scaled_arguments(
        self,
        guess: _Guess,
        nodes: _NodeGuess,
        bounds: _NodeBounds,
        T: float,
        time_weight: float,
        warm_start: SmoothResult | None,
    ) -> _Scaled:
        """The solver's arguments in its scaled variables q / L and q̇ T_ref / L, with the
        objective's reference value (its value at the guess)."""
        p = bounds.p
        L = self.scale(nodes.Q0)
        T_ref = T
        p[2], p[self._p_L : self._p_end] = T_ref, L
        qs, ds = 1.0 / L, T_ref / L
        lbx = np.r_[(bounds.LBQ * qs).ravel(), (bounds.LBD * ds).ravel()]
        ubx = np.r_[(bounds.UBQ * qs).ravel(), (bounds.UBD * ds).ravel()]
        x0 = np.r_[(nodes.Q0 * qs).ravel(), (nodes.D0 * ds).ravel()]
        if self.free_duration:
            T_lo, T_hi = guess.T_bounds  # type: ignore[misc]
            lbx, ubx, x0 = np.r_[lbx, T_lo], np.r_[ubx, T_hi], np.r_[x0, T]
        x0 = np.clip(x0, lbx, ubx)
        p[1] = 1.0
        cost_guess = float(self.f_cost(x0, p))
        p[1] = cost_guess + (time_weight * T if self.free_duration else 0.0)
        if not p[1] > 1e-300:
            p[1] = 1.0
        # the interpolant's bounds contain the given ends (a segment that ends on a limit
        # reaches it within the planner's event tolerance, possibly a rounding beyond)
        ends = [guess.q[0]] + ([bounds.LBQ[-1]] if self.end is EndMode.CONFIGURATION else [])
        lbg, ubg = self._g_bounds(
            np.minimum.reduce([bounds.lbq, *ends]),
            np.maximum.reduce([bounds.ubq, *ends]),
            L,
            bounds.v_max,
            bounds.a_max,
        )
        args = {"x0": x0, "p": p, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        if warm_start is not None and warm_start.lam_x is not None:
            args["lam_x0"], args["lam_g0"] = warm_start.lam_x, warm_start.lam_g
        return _Scaled(args=args, L=L, T_ref=T_ref)

    def _run(self, args: dict[str, object], warm_start: SmoothResult | None) -> _Run:
        """One IPOPT call (the warm-start solver when the warm start has multipliers)."""
        solver = self.solver
        if warm_start is not None and warm_start.lam_x is not None:
            solver = self.warm_solver
        t0 = time.perf_counter()
        sol = solver(**args)
        solve_time = time.perf_counter() - t0
        stats = solver.stats()
        return _Run(
            x=np.asarray(sol["x"], dtype=float).ravel(),
            lam_x=np.asarray(sol["lam_x"], dtype=float).ravel(),
            lam_g=np.asarray(sol["lam_g"], dtype=float).ravel(),
            ipopt_status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", -1)),
            solve_time=solve_time,
        )

    def _result(
        self,
        guess: _Guess,
        bounds: _NodeBounds,
        scaled: _Scaled,
        run: _Run,
        T: float,
        limits: SegmentLimits,
    ) -> SmoothResult:
        """The solver's nodes unscaled, re-checked (``check``) and classified."""
        N, n_q = self.n_nodes, self.system.n_q
        xs, L = run.x, scaled.L
        Qs = xs[: n_q * N].reshape(N, n_q) * L
        Ds = xs[n_q * N : 2 * n_q * N].reshape(N, n_q) * (L / scaled.T_ref)
        Qs[0] = guess.q[0]  # exactly (the scaling's rounding aside)
        if self.end is EndMode.CONFIGURATION:
            Qs[-1] = bounds.LBQ[-1]
        Ts = float(xs[-1]) if self.free_duration else T
        effort = float(self.f_cost(xs, bounds.p))
        node_times = guess.times[0] + np.linspace(0.0, 1.0, N) * Ts
        theta_ddot = knot_accelerations(
            node_times, Qs[:, self.theta_index], Ds[:, self.theta_index]
        )
        cost = acceleration_cost(node_times, Qs[:, self.theta_index], Ds[:, self.theta_index])
        check = self.check(Qs, Ds, Ts, limits)
        status, message = _classify(run.ipopt_status, check)
        return SmoothResult(
            status=status,
            ipopt_status=run.ipopt_status,
            message=message,
            iterations=run.iterations,
            solve_time=run.solve_time,
            times=node_times,
            q=Qs,
            qdot=Ds,
            theta_dot=Ds[:, self.theta_index],
            cost=cost,
            effort=effort,
            theta_ddot=theta_ddot,
            max_closure_residual=check.max_closure_residual,
            max_eq45_residual=check.max_eq45_residual,
            node_closure_residual=check.node_closure_residual,
            node_eq45_residual=check.node_eq45_residual,
            min_margin=check.min_margin,
            tightest=check.tightest,
            lam_x=run.lam_x,
            lam_g=run.lam_g,
        )

    @property
    def warm_solver(self) -> ca.Function:
        """The same NLP with IPOPT's warm-start options (built on first use)."""
        if self._warm_solver is None:
            options = dict(self._options)
            options.update(
                {
                    "ipopt.warm_start_init_point": "yes",
                    "ipopt.warm_start_bound_push": SMOOTH_WARM_START_PUSH,
                    "ipopt.warm_start_bound_frac": SMOOTH_WARM_START_PUSH,
                    "ipopt.warm_start_slack_bound_push": SMOOTH_WARM_START_PUSH,
                    "ipopt.warm_start_slack_bound_frac": SMOOTH_WARM_START_PUSH,
                    "ipopt.warm_start_mult_bound_push": SMOOTH_WARM_START_PUSH,
                    "ipopt.mu_init": SMOOTH_WARM_START_PUSH,
                }
            )
            self._warm_solver = ca.nlpsol("smooth_warm", "ipopt", self._nlp, options)
        return self._warm_solver

    # ------------------------------------------------------------------ bounds
    @staticmethod
    def scale(Q: np.ndarray) -> np.ndarray:
        """Per-coordinate scale L (n_q,) of a path Q (N, n_q): the largest of its magnitude
        and its spread, floored at 1e-3 of the largest such scale (so that coordinates that
        do not move still get a scale of the system's size)."""
        Q = np.asarray(Q, dtype=float)
        L = np.maximum(np.abs(Q).max(axis=0), np.ptp(Q, axis=0))
        floor = 1e-3 * max(float(L.max()), 1e-12)
        return np.maximum(L, floor)

    def _q_bounds(self, limits: SegmentLimits) -> tuple[np.ndarray, np.ndarray]:
        system = self.system
        lb, ub = np.full(system.n_q, -np.inf), np.full(system.n_q, np.inf)
        patches = dict(limits.fingertip_patches or {})
        unknown = set(patches) - {f.name for f in system.fingers}
        if unknown:
            raise ValueError(f"fingertip_patches: unknown fingers {sorted(unknown)}")
        for i, finger in enumerate(system.fingers):
            th = np.arange(system.n_q)[system.theta_slice(i)]
            if limits.joint_limits:
                lb[th] = [j.lower for j in finger.chain.joints]
                ub[th] = [j.upper for j in finger.chain.joints]
            ph = np.arange(system.n_q)[system.phi_slice(i)]
            if limits.object_patch is not None:
                (u0, u1), (v0, v1) = limits.object_patch
                lb[ph[:2]], ub[ph[:2]] = (u0, v0), (u1, v1)
            if finger.name in patches:
                (u0, u1), (v0, v1) = patches[finger.name]
                lb[ph[2:4]], ub[ph[2:4]] = (u0, v0), (u1, v1)
        return lb, ub

    def _per_joint(self, value: object, name: str) -> np.ndarray | None:
        """A positive number or one per joint, as (Σ n_i,); None stays None."""
        if value is None:
            return None
        array = np.asarray(value, dtype=float)
        if array.ndim > 1 or array.size not in (1, self.n_theta):
            raise ValueError(
                f"{name}: expected one number or {self.n_theta} (one per joint), got shape "
                f"{array.shape}"
            )
        array = np.broadcast_to(array.ravel(), (self.n_theta,)).copy()
        if not np.all(array > 0):
            raise ValueError(f"{name}: expected positive values, got {array}")
        return array

    def _qdot_bounds(self, limits: SegmentLimits) -> tuple[np.ndarray, np.ndarray]:
        lb, ub = np.full(self.system.n_q, -np.inf), np.full(self.system.n_q, np.inf)
        v = self._per_joint(limits.joint_velocity, "joint_velocity")
        if v is not None:
            lb[self.theta_index], ub[self.theta_index] = -v, v
        return lb, ub

    def _crossed(self, q: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> str:
        bad = np.flatnonzero((q < lb + SMOOTH_MARGIN_TOL) | (q > ub - SMOOTH_MARGIN_TOL))
        if bad.size == 0:
            return ""
        k = int(bad[0])
        return f"the bound [{lb[k]:.6g}, {ub[k]:.6g}] of q[{k}] = {q[k]:.6g}"

    def _not_run(self, N, T, t0, Q0, D0, why: str) -> SmoothResult:
        return SmoothResult(
            status=SmoothStatus.INFEASIBLE,
            ipopt_status=None,
            message=why,
            iterations=0,
            solve_time=0.0,
            times=t0 + np.linspace(0, T, N),
            q=np.full_like(Q0, np.nan),
            qdot=np.full_like(D0, np.nan),
            theta_dot=np.full((N, self.n_theta), np.nan),
            cost=math.nan,
            effort=math.nan,
            theta_ddot=np.full((N, self.n_theta), np.nan),
            max_closure_residual=math.nan,
            max_eq45_residual=math.nan,
            node_closure_residual=math.nan,
            node_eq45_residual=math.nan,
            min_margin=math.nan,
            tightest=None,
        )

    # ------------------------------------------------------------------ re-check
    def check(self, Q: np.ndarray, D: np.ndarray, T: float, limits: SegmentLimits) -> SegmentCheck:
        """Residuals and margins of the nodes (Q, D (N, n_q), duration T) outside the optimiser.

        The cubic Hermite interpolant (``planner.timing.interpolant``) is sampled ``CHECK_SAMPLES``
        times per interval; on each sample the closure residual (eq. 35), Q~ J~ φ̇ (eq. 45, φ̇
        of the interpolant) and the imposed limit margins (``models.limits.joint_margins``/
        ``patch_margins``, the joint velocity limits) are evaluated, and the joint
        acceleration limits at both ends of every interval (where the linear acceleration is
        largest).

        Parameters
        ----------
        Q, D : shape (N, n_q)
            The node configurations and their rates.
        T
            The duration (s).
        limits
            The limits imposed (``SegmentLimits``).

        Returns
        -------
        SegmentCheck
        """
        N = self.n_nodes
        h = T / (N - 1)
        node_times = np.linspace(0.0, T, N)
        Qf, Df, _ = evaluate(node_times, Q, D, fine_times(node_times, CHECK_SAMPLES))
        Af = interval_accelerations(node_times, Q, D).reshape(-1, Q.shape[1])
        mids = [hermite(Q[k], D[k], Q[k + 1], D[k + 1], h, [0.5]) for k in range(N - 1)]
        mid_q = np.vstack([m[0] for m in mids])
        mid_d = np.vstack([m[1] for m in mids])
        f_check = self.f_check.map(Qf.shape[0])
        r_fine, e_fine = (np.asarray(v) for v in f_check(Qf.T, Df.T))
        r_node, e_node = (np.asarray(v) for v in self.f_check.map(N)(Q.T, D.T))
        e_mid = np.asarray(self.f_phys.map(N - 1)(mid_q.T, mid_d.T))
        amax = lambda a: float(np.abs(a).max(initial=0.0))  # noqa: E731
        margins = self._margins(Qf, Df, limits, Af)
        tightest = min(margins, key=lambda m: m.value) if margins else None
        margin = tightest.value if tightest is not None else math.inf
        node_closure, node_eq45 = amax(r_node), max(amax(e_node), amax(e_mid))
        node_margins = self._margins(Q, D, limits)
        node_margin = min((m.value for m in node_margins), default=math.inf)
        why = []
        if node_closure > SMOOTH_NODE_RESIDUAL_TOL:
            why.append(f"the node closure residual is {node_closure:.3g}")
        if node_eq45 > SMOOTH_NODE_RESIDUAL_TOL:
            why.append(f"the node eq. 45 residual is {node_eq45:.3g}")
        if node_margin < SMOOTH_MARGIN_TOL:
            why.append(f"a limit is crossed on the nodes ({node_margin:.3g})")
        return SegmentCheck(
            max_closure_residual=amax(r_fine),
            max_eq45_residual=amax(e_fine),
            node_closure_residual=node_closure,
            node_eq45_residual=node_eq45,
            min_margin=margin,
            tightest=tightest,
            why="; ".join(why),
        )

    def _margins(
        self,
        Qf: np.ndarray,
        Df: np.ndarray,
        limits: SegmentLimits,
        Af: np.ndarray | None = None,
    ) -> list[Margin]:
        """The imposed limits' tightest margin over the samples (values Qf and rates Df (k,
        n_q); accelerations Af (j, n_q) when given), one ``Margin`` per limit."""
        system = self.system
        worst: dict[LimitId, Margin] = {}

        def keep(margin: Margin) -> None:
            key = margin.limit
            if key not in worst or margin.value < worst[key].value:
                worst[key] = margin

        patches = dict(limits.fingertip_patches or {})
        for qk in Qf:
            if limits.joint_limits:
                for margin in joint_margins(system, qk):
                    keep(margin)
            if patches or limits.object_patch is not None:
                for margin in patch_margins(system, qk, patches, limits.object_patch):
                    kind = margin.limit.kind
                    tip = kind is LimitKind.FINGERTIP_PATCH and margin.where in patches
                    obj = kind is LimitKind.OBJECT_PATCH and limits.object_patch is not None
                    if tip or obj:
                        keep(margin)
        joints = [(i, j) for i, f in enumerate(system.fingers) for j in f.chain.joints]
        rates = [(LimitKind.JOINT_VELOCITY, limits.joint_velocity, Df, "/s")]
        if Af is not None:
            rates.append((LimitKind.JOINT_ACCELERATION, limits.joint_acceleration, Af, "/s²"))
        for kind, bound, values, per in rates:
            v = self._per_joint(bound, kind.value)
            if v is None:
                continue
            slack = v - np.abs(values[:, self.theta_index])
            for k, (finger, joint) in enumerate(joints):
                unit = ("rad" if joint.kind.value == "revolute" else "m") + per
                limit = LimitId(kind, joint.name, (finger,))
                keep(Margin(limit, float(slack[:, k].min()), unit))
        return list(worst.values())


# ---------------------------------------------------------------------------- cache
_CACHE: weakref.WeakKeyDictionary[GraspedSystem, dict[tuple, SegmentSmoother]] = (
    weakref.WeakKeyDictionary()
)


def smoother_for(
    system: GraspedSystem,
    n_nodes: int,
    end: EndMode | str = EndMode.CONFIGURATION,
    object_path: bool = False,
    free_duration: bool = False,
    start_at_rest: bool = False,
    end_at_rest: bool = False,
    hessian: str = "exact",
    max_iter: int = 300,
) -> SegmentSmoother:
    """The cached ``SegmentSmoother`` of (system, n_nodes, structure): built once, reused.

    The cache holds the system weakly; the keywords are those of ``SegmentSmoother``.
    """
    structure = {
        "n_nodes": int(n_nodes),
        "end": EndMode(end),
        "object_path": bool(object_path),
        "free_duration": bool(free_duration),
        "start_at_rest": bool(start_at_rest),
        "end_at_rest": bool(end_at_rest),
        "hessian": str(hessian),
        "max_iter": int(max_iter),
    }
    key = tuple(structure.values())
    per_system = _CACHE.setdefault(system, {})
    if key not in per_system:
        per_system[key] = SegmentSmoother(system, **structure)
    return per_system[key]


def smooth_segment(
    system: GraspedSystem,
    times: Sequence[float] | np.ndarray,
    q: np.ndarray,
    n_nodes: int = 50,
    *,
    end: EndMode | str = EndMode.CONFIGURATION,
    free_duration: bool = False,
    hessian: str = "exact",
    **solve_options: object,
) -> SmoothResult:
    """Smooth one segment with a cached NLP: ``smoother_for(...).solve(times, q, ...)``."""
    smoother = smoother_for(
        system, n_nodes, end=EndMode(end), free_duration=free_duration, hessian=hessian
    )
    return smoother.solve(times, q, **solve_options)  # type: ignore[arg-type]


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
    old ones keep their diagnostics, being the same configurations). A segment
    without a path (read from a file) is timed along the cubic spline of its samples
    (``planner.timing.interpolant.SplinePath``).

    Why not the collocation of ``SegmentSmoother``: its cubic interpolant between nodes
    closes the chain only to O(h⁴); with the ends at rest, 20 nodes left closure residuals
    of 3e-8 (baton, §3.5) and 2e-6 (the ball's first segment) between nodes, and the baton
    needed 77 nodes (44 s) for 1e-9. Velocity control's path closes everywhere, and its time
    law is an NLP of one variable per interior grid point.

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
    (s) (``smooth_plan``)."""
    solve_started = time.perf_counter()
    path = segment.path or SplinePath.through(segment.t, segment.q)
    # the grid: the segment's own samples (their diagnostics stay valid: the same
    # configurations), each interval cut in equal parts so that there are at least
    # smooth_nodes intervals
    knots = np.asarray(path.knots, dtype=float)
    grid, raw_index = _time_law_grid(knots, settings.fewest)
    intervals = grid.size - 1
    built = time.perf_counter()
    theta_index = settings.theta_index
    nlp = timing_nlp(intervals, theta_index.size)  # built once per process and size
    build_time = time.perf_counter() - built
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
        rest_guess(grid, cruise, ramp),
    )
    law = result.law
    record = SmoothedSegment(
        segment=k,
        status="solved" if result.success else "failed",
        ipopt_status=result.ipopt_status,
        message="solved" if result.success else f"IPOPT: {result.ipopt_status}",
        iterations=result.iterations,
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
        f"{law.duration:.3g} s ({result.iterations} IPOPT iterations, "
        f"{record.solve_time_s:.2f} s)"
    )
    return _TimedSegment(timed, record, line, "", build_time)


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
