"""Kinematics-based velocity control (paper §3.3.3) and its integration with limit events.

Two paradigms, both written on the kinematics of ``models`` (every formula is a CasADi
expression there; here it is compiled to C with ``models.compiled.compile_function`` and the
linear algebra is done in numpy on its outputs, except in the integrator's right-hand side:
there eq. 50 is solved inside one compiled call, ``_eq50_rates``, wherever every J~_eri is
well conditioned, and by numpy's SVD elsewhere):

* **object-velocity control** (eqs. 49-50): for a wanted object body velocity ``v`` solve
  ``v = J~_eri [θ̇_i; ṽ_cri]`` finger by finger (``GraspedSystem.reduced_extended_jacobian``),
  then ``ṽ_ci = B_i ṽ_cri`` (``virtual_joint_basis``) and ``φ̇_i`` by the contact equations
  (``models.contact.contact_equations``);
* **contact-velocity control** (eq. 38): for wanted contact velocities ``ṽ_c`` solve
  ``J~_c ṽ_c = J_f θ̇`` for θ̇ (``GraspedSystem.contact_closure_matrices``), then φ̇ as above.

``integrate`` follows an object motion: q̇ = [θ̇_1; φ̇_1; …] from object-velocity control,
``scipy.integrate.solve_ivp`` (DOP853), terminal events where a signed limit margin (e.g. a
contact patch edge, ``models.limits.patch_margins``) reaches zero, an optional goal (total
rotation angle, time), and a closure check (and Gauss-Newton projection) of the samples.

Conventions: SI units, radians. Twists are ``[v; ω]``. The object velocity is the body
velocity of T_PO in the object frame, ``v = γ1(T_PO^{-1} dT_PO/dt)`` (what eqs. 49-50 give).
Contact velocities ``ṽ_ci = [v_x, v_y, v_z, ω_x, ω_y, ω_z]`` are the object's velocity
relative to fingertip i in the object contact frame C_coi (correction B). The configuration
is ``q = [θ_1; φ_1; …; θ_m; φ_m]`` with ``φ_i = [u_oi; u_fi; ψ_i]``.

Least squares mixes units: the residual of eq. 50 is the Euclidean norm of a twist (m/s and
rad/s together) and the minimum-norm solution the Euclidean norm of [θ̇_i; ṽ_cri] (m/s or
rad/s per joint, rad/s per virtual joint). Where that matters, scale the problem first.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import weakref
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np
import scipy.integrate

from hyperjump.models.compiled import CompiledFunction
from hyperjump.models.contact import contact_equations
from hyperjump.models.contact_types import virtual_joint_basis
from hyperjump.models.limits import LimitId, Margin, Patch, patch_margins
from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    CLOSURE_PROJECTION_ITERATIONS,
    CONTACT_RESIDUAL_RTOL,
    DRIFT_TOL,
    EVENT_SLACK,
    INTEGRATION_ATOL,
    INTEGRATION_RTOL,
    PROJECTION_TOL,
    RANK_RTOL,
    RATES_CONDITION_MAX,
    START_DESCENT_RTOL,
    START_MARGIN_TOL,
    TWIST_RESIDUAL_RTOL,
    VELOCITY_ATOL,
)

# ---------------------------------------------------------------- settings (tolerances are
# in models/tolerances.py)

#: The ODE method: an explicit 8th-order Runge-Kutta with 7th-order dense output.
INTEGRATION_METHOD = "DOP853"

# After a run, samples whose closure residual exceeds ``DRIFT_TOL`` are projected back onto
# the closure manifold. A limit event fires where its margin reaches -``EVENT_SLACK``, not
# zero; a limit the motion does cross from the start is found by the probe below.

#: The power of the smooth minimum that time-scales a motion to the joint velocity limits:
#: where two limits bind at once the motion is at most 2^(1/p) - 1 = 2.2 % slower than the
#: sharp minimum would allow (dimensionless).
TIME_SCALING_POWER = 32

#: A limit on its boundary at the start is probed this far (the largest entry of q, m or rad)
#: along the motion to see whether the motion crosses it at once.
START_PROBE = 1e-7
#: ... and it is crossed when its margin falls by more than this over the probe (its unit):
#: ``START_DESCENT_RTOL`` of the probe, far above rounding (a contact that does not move).
START_DESCENT = START_DESCENT_RTOL * START_PROBE


# ---------------------------------------------------------------- results


@dataclass(frozen=True)
class ObjectVelocityResult:
    """Object-velocity control at one configuration (eqs. 49-50).

    Attributes
    ----------
    v_object : (6,)
        The wanted object body velocity [v; ω] (m/s, rad/s), object frame.
    theta_dot : (Σ n_i,)
        Joint rates θ̇ = [θ̇_1; …; θ̇_m] (m/s or rad/s).
    virtual_joint_rates : tuple of (k_i,)
        ṽ_cri per finger: the instantaneous virtual-joint rates (eq. 46), rad/s or m/s.
    contact_velocities : (m, 6)
        ṽ_ci = B_i ṽ_cri per finger, in C_coi.
    phi_dot : (m, 5)
        φ̇_i = [u̇_oi; u̇_fi; ψ̇_i] from the contact equations.
    q_dot : (n_q,)
        [θ̇_1; φ̇_1; …] in the layout of q.
    ranks : tuple of int
        rank(J~_eri) per finger.
    columns : tuple of int
        n_i + k_i per finger: J~_eri is 6 x columns[i].
    residuals : (m, 6)
        J~_eri [θ̇_i; ṽ_cri] - v per finger (m/s, rad/s).
    tolerance : float
        The residual bound of the achievability test (m/s or rad/s).
    """

    v_object: np.ndarray
    theta_dot: np.ndarray
    virtual_joint_rates: tuple[np.ndarray, ...]
    contact_velocities: np.ndarray
    phi_dot: np.ndarray
    q_dot: np.ndarray
    ranks: tuple[int, ...]
    columns: tuple[int, ...]
    residuals: np.ndarray
    tolerance: float

    @property
    def residual(self) -> float:
        """Largest entry of any finger's eq. 50 residual (m/s or rad/s)."""
        return float(np.abs(self.residuals).max())

    @property
    def full_rank(self) -> bool:
        """rank(J~_eri) = 6 for every finger: any twist is achievable (§3.3.3)."""
        return all(r == 6 for r in self.ranks)

    @property
    def least_squares(self) -> tuple[bool, ...]:
        """Per finger: J~_eri is not square and full rank, so the solution is the
        minimum-norm least-squares one (unique only when square and full rank)."""
        return tuple(not (r == 6 and c == 6) for r, c in zip(self.ranks, self.columns, strict=True))

    @property
    def achievable(self) -> bool:
        """Every finger follows v: full rank, or the residual within ``tolerance``."""
        return self.full_rank or self.residual <= self.tolerance


@dataclass(frozen=True)
class ContactVelocityResult:
    """Contact-velocity control at one configuration (eq. 38).

    Attributes
    ----------
    v_contacts : (m, 6)
        The wanted contact velocities ṽ_ci, in C_coi.
    theta_dot : (Σ n_i,)
        Joint rates solving J_f θ̇ = J~_c ṽ_c (minimum norm, or with the redundant part chosen
        to give ``v_object_wanted``).
    phi_dot : (m, 5)
        φ̇_i from the contact equations.
    q_dot : (n_q,)
        [θ̇_1; φ̇_1; …].
    rank : int
        rank(J_f); below Σ n_i the joint rates have Σ n_i - rank redundant directions, below
        6(m-1) only a restricted set of contact velocities is achievable (§3.3.3).
    residuals : (6(m-1),)
        J_f θ̇ - J~_c ṽ_c (m/s, rad/s, in the frames of eq. 39).
    tolerance : float
        The residual bound of the achievability test (m/s or rad/s).
    v_object : (6,)
        The object body velocity that results, J~_e1 [θ̇_1; ṽ_c1] (eq. 34).
    physical_residual : float
        Largest entry of Q~ ṽ_c (eq. 44 with the contact-maintenance rows): how far the
        wanted contact velocities violate the physical constraints (m/s or rad/s).
    """

    v_contacts: np.ndarray
    theta_dot: np.ndarray
    phi_dot: np.ndarray
    q_dot: np.ndarray
    rank: int
    residuals: np.ndarray
    tolerance: float
    v_object: np.ndarray
    physical_residual: float

    @property
    def residual(self) -> float:
        """Largest entry of the eq. 38 residual (m/s or rad/s)."""
        return float(np.abs(self.residuals).max()) if self.residuals.size else 0.0

    @property
    def redundancy(self) -> int:
        """Σ n_i - rank(J_f): joint-rate directions eq. 38 leaves free."""
        return self.theta_dot.size - self.rank

    @property
    def achievable(self) -> bool:
        """J_f θ̇ = J~_c ṽ_c within ``tolerance``."""
        return self.residual <= self.tolerance


@dataclass(frozen=True)
class Limit:
    """A generalized joint limit as a signed margin function of q.

    Attributes
    ----------
    name
        For reports, e.g. ``fingertip_patch:f3``.
    margin
        q (n_q,) -> float: > 0 inside, 0 on the boundary, < 0 outside.
    id
        Which limit it is (``models.limits.LimitId``), for code that acts on it; None for an
        ad-hoc limit.
    """

    name: str
    margin: Callable[[np.ndarray], float]
    id: LimitId | None = None


class Status(enum.Enum):
    """How an integration ended."""

    LIMIT = "limit"  # a limit margin reached zero (terminal event)
    GOAL_ANGLE = "goal_angle"  # the object turned by the goal angle
    TIME = "time"  # t_max (or the end of the progress asked for) reached
    NOT_ACHIEVABLE = "not_achievable"  # the twist could not be followed (eq. 50 residual)
    LIMIT_AT_START = "limit_at_start"  # a limit was already crossed at q0
    SOLVER_FAILED = "solver_failed"  # solve_ivp reported a failure


@dataclass(frozen=True)
class Trajectory:
    """One velocity segment: samples of the motion and how it ended.

    Attributes
    ----------
    t : (N,)
        Sample times (s), from 0 to the end time.
    s : (N,)
        Progress at the samples, from 0 (``follow``; equal to ``t`` for ``integrate``).
    speed : (N,)
        ds/dt at the samples: the nominal speed, or less where a joint velocity limit holds
        the motion back (time scaling).
    q : (N, n_q)
        Configurations (after projection, when it was needed).
    theta_dot : (N, Σ n_i)
        Joint rates at the samples.
    q_dot : (N, n_q)
        [θ̇; φ̇] at the samples.
    T_PO : (N, 4, 4)
        Object poses in the palm.
    rotation_angle : (N,)
        Accumulated object rotation ∫|ω| dt (rad).
    closure_before, closure_after : (N,)
        Largest entry of the closure residual (m or rad) before and after projection.
    projected : bool
        Whether any sample was projected (its drift exceeded ``DRIFT_TOL``).
    status
        How it ended.
    limit
        The limit that ended it (``Status.LIMIT``, ``Status.LIMIT_AT_START``), or None.
    n_steps, nfev
        Accepted solver steps and right-hand-side evaluations.
    max_twist_residual : float
        Largest eq. 50 residual seen at the samples (m/s or rad/s).
    message : str
        The solver's message or the reason it did not start.
    path : DensePath, optional
        The geometric path between the samples (``follow``, when the integration ran).
    """

    t: np.ndarray
    s: np.ndarray
    speed: np.ndarray
    q: np.ndarray
    theta_dot: np.ndarray
    q_dot: np.ndarray
    T_PO: np.ndarray
    rotation_angle: np.ndarray
    closure_before: np.ndarray
    closure_after: np.ndarray
    projected: bool
    status: Status
    limit: Limit | None
    n_steps: int
    nfev: int
    max_twist_residual: float
    message: str = ""
    path: DensePath | None = None

    @property
    def event(self) -> str | None:
        """The name of the limit that ended it, for reports; None when no limit did."""
        return None if self.limit is None else self.limit.name

    @property
    def event_limit(self) -> LimitId | None:
        """The ``LimitId`` of the limit that ended it, when it has one."""
        return None if self.limit is None else self.limit.id

    @property
    def t_end(self) -> float:
        """End time (s)."""
        return float(self.t[-1])

    @property
    def q_end(self) -> np.ndarray:
        """The final configuration (n_q,)."""
        return self.q[-1]


@dataclass(frozen=True)
class CertifiedRates:
    """Object-velocity control (eqs. 49-50) where every J~_eri is well conditioned, from the
    one-call kernel ``VelocityKinematics.rates``: what the integrator needs of an
    ``ObjectVelocityResult`` (same attributes, same meaning), without the per-finger parts.

    Attributes
    ----------
    v_object : (6,)
        The wanted object body velocity [v; ω] (m/s, rad/s), object frame.
    q_dot : (n_q,)
        [θ̇_1; φ̇_1; …] in the layout of q.
    theta_dot : (Σ n_i,)
        Joint rates θ̇ = [θ̇_1; …; θ̇_m] (m/s or rad/s).
    residual : float
        Largest entry of any finger's eq. 50 residual (m/s or rad/s): rounding.
    tolerance : float
        The residual bound of the achievability test (m/s or rad/s).
    """

    v_object: np.ndarray
    q_dot: np.ndarray
    theta_dot: np.ndarray
    residual: float
    tolerance: float

    @property
    def full_rank(self) -> bool:
        """Always True: a condition bound of at most ``RATES_CONDITION_MAX`` means rank 6."""
        return True

    @property
    def achievable(self) -> bool:
        """Always True (full rank)."""
        return True


# ---------------------------------------------------------------- the compiled kinematics


def _eq50_rates(system: GraspedSystem, q: ca.SX, v: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Object-velocity control (eqs. 49-50) as one expression, for the integrator.

    Per finger, the minimum-norm solution of v = J~_eri x_i through the QR factorisation
    J~_eri^T = Q R (``casadi.qr``, modified Gram-Schmidt): x_i = Q R^{-T} v; then
    ṽ_ci = B_i ṽ_cri and φ̇_i from the contact equations.

    Parameters
    ----------
    q : SX (n_q,)
        The configuration.
    v : SX (6,)
        The object body velocity [v; ω] (m/s, rad/s).

    Returns
    -------
    q_dot : SX (n_q,)
        [θ̇_1; φ̇_1; …].
    residuals : SX (6m,)
        J~_eri x_i - v per finger (m/s, rad/s).
    bounds : SX (m,)
        ||R||_F ||R^{-1}||_F per finger, an upper bound of the 2-norm condition number of
        J~_eri (dimensionless): where it is small, J~_eri has rank 6 and x_i is the
        minimum-norm solution to rounding (the SVD route's, ``_object_velocity``). +inf for
        a finger with fewer than 6 columns (never rank 6).
    """
    q_dot = ca.SX.zeros(system.n_q)
    residuals, bounds = [], []
    for i, finger in enumerate(system.fingers):
        J = system.reduced_extended_jacobian(q, i)
        if J.shape[1] < 6:
            x, bound = ca.SX.zeros(J.shape[1]), ca.SX(math.inf)
        else:
            Q, R = ca.qr(J.T)
            R_inv = ca.solve(R, ca.SX.eye(6))  # R is upper triangular: back substitution
            x = ca.mtimes(Q, ca.mtimes(R_inv.T, v))
            bound = ca.norm_fro(R) * ca.norm_fro(R_inv)
        n = finger.n_joints
        v_c = ca.mtimes(ca.DM(virtual_joint_basis(system.contact_types[i])), x[n:])
        q_dot[system.theta_slice(i)] = x[:n]
        q_dot[system.phi_slice(i)] = contact_equations(
            system.object_surface, finger.tip, q[system.phi_slice(i)], v_c
        )
        residuals.append(ca.mtimes(J, x) - v)
        bounds.append(bound)
    return q_dot, ca.vertcat(*residuals), ca.vertcat(*bounds)


class VelocityKinematics:
    """The compiled functions of one system that velocity control needs, each compiled (or
    taken from the cache) when first asked for: a look-ahead run of one finger needs only
    ``rates`` and ``object_pose``; the SVD route adds ``reduced_extended`` and ``phi_dot``,
    contact-velocity control ``closure_matrices``.

    * ``reduced_extended``: q -> (J~_er_1, …, J~_er_m) (eq. 50);
    * ``phi_dot``: (q, ṽ_c (6m,)) -> φ̇ (5m,) (the contact equations, per finger);
    * ``closure_matrices``: q -> (J~_c, J_f, J~_e1) (eqs. 38-39 and eq. 34 for finger 1);
    * ``object_pose``: q -> T_PO;
    * ``rates``: (q, v (6,)) -> (q̇ (n_q,), eq. 50 residuals (6m,), condition bounds (m,)):
      object-velocity control in one call (``_eq50_rates``), exact where every bound is at most
      ``RATES_CONDITION_MAX``; the integrator's right-hand side.
    """

    def __init__(self, system: GraspedSystem) -> None:
        self.system = system
        self.bases = [virtual_joint_basis(c) for c in system.contact_types]
        self.n_joints = [f.n_joints for f in system.fingers]
        self.theta_index = system.theta_index
        self.phi_index = system.phi_index
        self.physical = system.physical_constraints(maintain_contact=True)

    def _symbols(self) -> tuple[ca.SX, ca.SX]:
        return ca.SX.sym("q", self.system.n_q), ca.SX.sym("v_c", 6 * self.system.m)

    @cached_property
    def reduced_extended(self) -> CompiledFunction:
        system = self.system

        def build() -> ca.Function:
            q, _ = self._symbols()
            jacobians = [system.reduced_extended_jacobian(q, i) for i in range(system.m)]
            return ca.Function("velocity_reduced_extended", [q], jacobians)

        return system.compile("velocity_reduced_extended", build)

    @cached_property
    def phi_dot(self) -> CompiledFunction:
        system = self.system

        def build() -> ca.Function:
            q, v_c = self._symbols()
            rates = [
                contact_equations(
                    system.object_surface,
                    system.fingers[i].tip,
                    q[system.phi_slice(i)],
                    v_c[6 * i : 6 * i + 6],
                )
                for i in range(system.m)
            ]
            return ca.Function("velocity_phi_dot", [q, v_c], [ca.vertcat(*rates)])

        return system.compile("velocity_phi_dot", build)

    @cached_property
    def closure_matrices(self) -> CompiledFunction:
        system = self.system

        def build() -> ca.Function:
            q, _ = self._symbols()
            J_c, J_f = system.contact_closure_matrices(q)
            J_e1 = system.extended_jacobian_tilde(q, 0)
            return ca.Function("velocity_closure_matrices", [q], [J_c, J_f, J_e1])

        return system.compile("velocity_closure_matrices", build)

    @cached_property
    def object_pose(self) -> CompiledFunction:
        system = self.system

        def build() -> ca.Function:
            q, _ = self._symbols()
            return ca.Function("velocity_object_pose", [q], [system.object_pose(q)])

        return system.compile("velocity_object_pose", build)

    @cached_property
    def rates(self) -> CompiledFunction:
        system = self.system

        def build() -> ca.Function:
            q, v = self._symbols()[0], ca.SX.sym("v", 6)
            q_dot, residuals, bounds = _eq50_rates(system, q, v)
            return ca.Function("velocity_rates", [q, v], [q_dot, residuals, bounds])

        return system.compile("velocity_rates", build)


_cache: weakref.WeakKeyDictionary[GraspedSystem, VelocityKinematics] = weakref.WeakKeyDictionary()


def velocity_kinematics(system: GraspedSystem) -> VelocityKinematics:
    """The compiled velocity kinematics of ``system`` (cached per system object)."""
    if not isinstance(system, GraspedSystem):
        raise ValueError(f"system: expected a GraspedSystem, got {type(system).__name__}")
    kin = _cache.get(system)
    if kin is None:
        kin = _cache[system] = VelocityKinematics(system)
    return kin


def _vector(value, size: int, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected finite numbers, got {array.tolist()}")
    return array


# ---------------------------------------------------------------- eqs. 49-50


def object_velocity_control(
    system: GraspedSystem, q: np.ndarray, v_object: np.ndarray
) -> ObjectVelocityResult:
    """Joint and contact rates that move the object with body velocity ``v_object`` (eq. 50).

    Parameters
    ----------
    system
        The grasped system.
    q : (n_q,)
        A closed configuration [θ_1; φ_1; …].
    v_object : (6,)
        Wanted object body velocity [v; ω] in the object frame (m/s, rad/s).

    Returns
    -------
    ObjectVelocityResult
        Per finger the minimum-norm least-squares solution of J~_eri x_i = v (exact and unique
        when J~_eri is square with rank 6), ranks, residuals and the achievability test.
    """
    kin = velocity_kinematics(system)
    q = _vector(q, system.n_q, "q")
    v = _vector(v_object, 6, "v_object")
    return _object_velocity(kin, q, v)


def _min_norm_solutions(
    matrices: Sequence[np.ndarray], v: np.ndarray
) -> list[tuple[np.ndarray, int]]:
    """Minimum-norm least-squares solutions of J x = v and rank(J) for each J (LAPACK gelsd:
    singular values above ``RANK_RTOL`` times the largest count, as in ``numerical_rank``)."""
    out = []
    for J in matrices:
        x, _, rank, _ = np.linalg.lstsq(J, v, rcond=RANK_RTOL)
        out.append((x, int(rank)))
    return out


def _twist_tolerance(v: np.ndarray) -> float:
    """The eq. 50 residual bound of the achievability test for the twist v (m/s or rad/s)."""
    return TWIST_RESIDUAL_RTOL * float(np.abs(v).max()) + VELOCITY_ATOL


def _control(
    kin: VelocityKinematics, q: np.ndarray, v: np.ndarray
) -> CertifiedRates | ObjectVelocityResult:
    """Object-velocity control at q: the one-call kernel where every finger's condition bound
    is at most ``RATES_CONDITION_MAX`` (a NaN bound is not), else the SVD route (exact rank
    test and minimum-norm least squares near a singularity)."""
    q_dot, residuals, bounds = kin.rates(q, v)
    if np.all(bounds <= RATES_CONDITION_MAX):
        residual = float(np.abs(residuals).max())
        return CertifiedRates(v, q_dot, q_dot[kin.theta_index], residual, _twist_tolerance(v))
    return _object_velocity(kin, q, v)


def _object_velocity(kin: VelocityKinematics, q: np.ndarray, v: np.ndarray) -> ObjectVelocityResult:
    system = kin.system
    J_er = kin.reduced_extended(q)
    thetas, rates, v_c, ranks, cols, residuals = [], [], [], [], [], []
    for i, (J, (x, rank)) in enumerate(zip(J_er, _min_norm_solutions(J_er, v), strict=True)):
        n = kin.n_joints[i]
        thetas.append(x[:n])
        rates.append(x[n:])
        v_c.append(kin.bases[i] @ x[n:])
        ranks.append(rank)
        cols.append(J.shape[1])
        residuals.append(J @ x - v)
    v_c = np.array(v_c)
    phi_dot = kin.phi_dot(q, v_c.ravel())[0]
    theta_dot = np.concatenate(thetas)
    q_dot = np.empty(system.n_q)
    q_dot[kin.theta_index] = theta_dot
    q_dot[kin.phi_index] = phi_dot
    return ObjectVelocityResult(
        v_object=v,
        theta_dot=theta_dot,
        virtual_joint_rates=tuple(rates),
        contact_velocities=v_c,
        phi_dot=phi_dot.reshape(system.m, 5),
        q_dot=q_dot,
        ranks=tuple(ranks),
        columns=tuple(cols),
        residuals=np.array(residuals),
        tolerance=_twist_tolerance(v),
    )


# ---------------------------------------------------------------- eq. 38


def contact_velocity_control(
    system: GraspedSystem,
    q: np.ndarray,
    v_contacts: np.ndarray,
    v_object: np.ndarray | None = None,
) -> ContactVelocityResult:
    """Joint rates that give the contact velocities ``v_contacts`` (eq. 38, §3.3.3).

    Eq. 38 fixes only the fingers' motion relative to each other: the motions of J_f's null
    space (for the baton, all three Cartesian fingertips translating together) move the
    whole grasp and are left free (§3.3.3, "redundant degrees of freedom which can be chosen
    as desired"). They are chosen for minimum norm, or, when ``v_object`` is given, so that
    the object's body velocity (eq. 34 through finger 1) is ``v_object`` as closely as the
    null space allows (eq. 38 keeps priority).

    Parameters
    ----------
    q : (n_q,)
        A closed configuration.
    v_contacts : (m, 6) or (6m,)
        ṽ_ci per finger, in C_coi.
    v_object : (6,), optional
        Secondary objective: the object body velocity (m/s, rad/s).
    """
    kin = velocity_kinematics(system)
    q = _vector(q, system.n_q, "q")
    m = system.m
    v_c = np.asarray(v_contacts, dtype=float)
    if v_c.shape == (m, 6):
        v_c = v_c.ravel()
    v_c = _vector(v_c, 6 * m, "v_contacts")
    J_c, J_f, J_e1 = kin.closure_matrices(q)
    b = J_c @ v_c
    ((theta_dot, rank),) = _min_norm_solutions([J_f], b)
    n1 = kin.n_joints[0]
    if v_object is not None:
        v_wanted = _vector(v_object, 6, "v_object")
        null = np.linalg.svd(J_f)[2][rank:].T  # J_f's null space
        A = J_e1[:, :n1] @ null[:n1]
        c = v_wanted - J_e1[:, :n1] @ theta_dot[:n1] - J_e1[:, n1:] @ v_c[:6]
        theta_dot = theta_dot + null @ np.linalg.lstsq(A, c, rcond=RANK_RTOL)[0]
    phi_dot = kin.phi_dot(q, v_c)[0]
    q_dot = np.empty(system.n_q)
    q_dot[kin.theta_index] = theta_dot
    q_dot[kin.phi_index] = phi_dot
    scale = float(np.abs(b).max()) if b.size else 0.0
    return ContactVelocityResult(
        v_contacts=v_c.reshape(m, 6),
        theta_dot=theta_dot,
        phi_dot=phi_dot.reshape(m, 5),
        q_dot=q_dot,
        rank=rank,
        residuals=J_f @ theta_dot - b,
        tolerance=CONTACT_RESIDUAL_RTOL * scale + VELOCITY_ATOL,
        v_object=J_e1 @ np.r_[theta_dot[:n1], v_c[:6]],
        physical_residual=float(np.abs(kin.physical @ v_c).max()),
    )


# ---------------------------------------------------------------- limits and twists


def margin_limits(
    system: GraspedSystem, margins: Callable[[np.ndarray], Sequence[Margin]]
) -> list[Limit]:
    """Margins of ``models.limits`` as one event ``Limit`` each, named and identified by their
    ``LimitId``: the adapter from the limits' one definition to velocity control's events.

    Parameters
    ----------
    system
        The system whose configurations q (n_q,) the limits take.
    margins
        q -> the same limits' ``Margin``s in the same order at every q (e.g.
        ``joint_margins``, ``patch_margins`` of ``system``).

    All limits evaluate ``margins`` once per configuration (q's bytes are the key: a fifth
    of the time of ``np.array_equal``, as ``KernelConstraint``'s).
    """
    memo: list = [None, None]  # q's bytes and the values at q

    def values(q: np.ndarray) -> list[float]:
        key = np.asarray(q, dtype=float).tobytes()
        if key != memo[0]:
            memo[0], memo[1] = key, [mg.value for mg in margins(q)]
        return memo[1]

    ids = [mg.limit for mg in margins(np.zeros(system.n_q))]
    return [Limit(str(i), lambda q, k=k: values(q)[k], i) for k, i in enumerate(ids)]


def patch_limits(
    system: GraspedSystem,
    fingertip_patches: Mapping[str, Patch] | None = None,
    object_patch: Patch | None = None,
) -> list[Limit]:
    """The contact-patch limits of ``models.limits.patch_margins`` as one ``Limit`` each
    (``margin_limits``).

    Names are ``fingertip_patch:<finger>`` and ``object_patch:<finger>``. A periodic
    coordinate is given an infinite range (e.g. ``(-math.inf, math.inf)`` for the angle
    around a cylinder).
    """
    return margin_limits(
        system, lambda q: patch_margins(system, q, fingertip_patches, object_patch)
    )


# ---------------------------------------------------------------- integration


@dataclass(frozen=True)
class SampleDensity:
    """Uniform samples of a motion: ``per_unit`` per unit of progress over its length (at
    least ``at_least``, both ends included)."""

    per_unit: float
    at_least: int = 2


TwistSource = np.ndarray | Sequence[float] | Callable[[float, np.ndarray], np.ndarray]


def integrate(
    system: GraspedSystem,
    q0: np.ndarray,
    twist: TwistSource,
    t_max: float,
    limits: Sequence[Limit] = (),
    goal_angle: float | None = None,
    samples: int | SampleDensity | Sequence[float] | None = None,
    project: str = "auto",
    rtol: float = INTEGRATION_RTOL,
    atol: float = INTEGRATION_ATOL,
    max_step: float = math.inf,
) -> Trajectory:
    """Move the object with a body twist under object-velocity control until an event.

    ``follow`` with time as the progress (ds/dt = 1) and no joint velocity limits.

    Parameters
    ----------
    q0 : (n_q,)
        A closed start configuration.
    twist
        The object body twist [v; ω] (6,) (constant), or ``twist(t, q) -> (6,)``.
    t_max
        Stop at this time at the latest (s).
    limits, goal_angle, samples, project, rtol, atol, max_step
        As ``follow`` (``samples`` in s).
    """
    if not (math.isfinite(t_max) and t_max > 0):
        raise ValueError(f"t_max: expected a positive finite time, got {t_max}")
    return follow(
        system,
        q0,
        twist,
        t_max,
        limits=limits,
        goal_angle=goal_angle,
        samples=samples,
        project=project,
        rtol=rtol,
        atol=atol,
        max_step=max_step,
    )


def follow(
    system: GraspedSystem,
    q0: np.ndarray,
    twist: TwistSource,
    s_end: float,
    limits: Sequence[Limit] = (),
    speed: float = 1.0,
    joint_velocity_limits: np.ndarray | None = None,
    goal_angle: float | None = None,
    samples: int | SampleDensity | Sequence[float] | None = None,
    project: str = "auto",
    rtol: float = INTEGRATION_RTOL,
    atol: float = INTEGRATION_ATOL,
    max_step: float = math.inf,
) -> Trajectory:
    """Follow an object motion given per unit of progress s, under object-velocity control
    (eqs. 49-50), until the end of the progress asked for or an event.

    The geometry is integrated in s: dq/ds = ``object_velocity_control(system, q, twist).q_dot``
    with the twist per unit of progress (joints and contact coordinates evolve together; plus
    the accumulated rotation angle ∫|ω| ds). Time follows from the speed ds/dt, which is
    ``speed`` where every joint allows it and less where a joint velocity limit holds the
    motion back (time scaling: ds/dt is a smooth minimum of the speed and every
    limit_j / |dθ_j/ds|, ``(speed^-p + Σ_j (|dθ_j/ds| / limit_j)^p)^(-1/p)`` with p =
    ``TIME_SCALING_POWER``, never above any of them, so that |θ̇_j| ≤ limit_j at every instant
    and the integrand stays smooth; the path is the same at any speed). The time is
    ``s / speed + τ`` with τ' = 1/(ds/dt) - 1/speed integrated beside q: exactly ``s / speed``
    when no joint comes near its limit.

    Parameters
    ----------
    q0 : (n_q,)
        A closed start configuration.
    twist
        The object body twist per unit of progress [v; ω] (6,) (constant), or
        ``twist(s, q) -> (6,)``.
    s_end
        Stop at this progress at the latest (> 0).
    limits
        Signed margins (``Limit``); the motion stops exactly where one reaches zero from
        inside (a terminal event, located by root finding on the dense output).
    speed
        The nominal ds/dt (> 0).
    joint_velocity_limits : (Σ n_i,), optional
        |θ̇_j| bounds (m/s or rad/s), > 0; None: no time scaling.
    goal_angle
        Stop when the object has turned by this total angle (rad), if given.
    samples
        None: the solver's steps; an int: that many uniform values of s over the motion; a
        ``SampleDensity``: uniform values, as many as it asks for over the motion's length; a
        sequence: those values of s (those before the end), always with the end.
    project
        ``"auto"``: project samples whose closure residual exceeds ``DRIFT_TOL`` back onto
        the manifold (Gauss-Newton, minimum-norm steps); ``"always"``; ``"never"``.
    rtol, atol
        ODE tolerances (``INTEGRATION_RTOL``, ``INTEGRATION_ATOL``).
    max_step
        Largest solver step in s. Events are detected by a sign change between steps: a
        limit that is crossed and re-entered within one step is missed, so bound the step
        when margins are not monotonic along the motion (the baton phase takes 6 steps).

    Returns
    -------
    Trajectory
        Ends with ``Status.LIMIT`` (``limit`` is the limit), ``GOAL_ANGLE``, ``TIME`` (the
        end of the progress), ``NOT_ACHIEVABLE`` (at the start, or when the eq. 50 residual
        leaves the tolerance), ``LIMIT_AT_START`` or ``SOLVER_FAILED``.
    """
    kin = velocity_kinematics(system)
    n_q = system.n_q
    q0 = _vector(q0, n_q, "q0")
    if not (math.isfinite(s_end) and s_end > 0):
        raise ValueError(f"s_end: expected a positive finite progress, got {s_end}")
    if not (math.isfinite(speed) and speed > 0):
        raise ValueError(f"speed: expected a positive finite ds/dt, got {speed}")
    if project not in ("auto", "always", "never"):
        raise ValueError(f"project: expected 'auto', 'always' or 'never', got {project!r}")
    if goal_angle is not None and not (math.isfinite(goal_angle) and goal_angle > 0):
        raise ValueError(f"goal_angle: expected a positive angle (rad), got {goal_angle}")
    bounds = None
    if joint_velocity_limits is not None:
        bounds = _vector(joint_velocity_limits, kin.theta_index.size, "joint_velocity_limits")
        if not np.all(bounds > 0):
            raise ValueError("joint_velocity_limits: expected positive numbers")
    field = _ControlField(kin, _twist_function(twist), speed, bounds)
    run = _Finisher(kin, field, project)
    y0 = np.r_[q0, 0.0, 0.0]
    stopped = _stopped_at_start(field, q0, limits)
    if stopped is not None:
        status, limit, message = stopped
        return run.finish(status, limit, message, np.zeros(1), y0[None])
    events, enders = _events(field, limits, goal_angle, n_q)
    sol = scipy.integrate.solve_ivp(
        field.rhs,
        (0.0, float(s_end)),
        y0,
        method=INTEGRATION_METHOD,
        rtol=rtol,
        atol=atol,
        events=events,
        dense_output=True,
        max_step=max_step,
    )
    n_steps, nfev = len(sol.t) - 1, int(sol.nfev)
    if sol.status == -1:
        return run.finish(Status.SOLVER_FAILED, None, sol.message, sol.t, sol.y.T, n_steps, nfev)
    status, limit = Status.TIME, None
    if sol.status == 1:
        fired = [k for k, te in enumerate(sol.t_events) if te.size]
        ender = enders[min(fired, key=lambda j: sol.t_events[j][0])]
        status, limit = (Status.LIMIT, ender) if isinstance(ender, Limit) else (ender, None)
    s_samples, Y = _samples(sol, samples, y0)
    return run.finish(status, limit, sol.message, s_samples, Y, n_steps, nfev, sol.sol)


def _twist_function(twist: TwistSource) -> Callable[[float, np.ndarray], np.ndarray]:
    """``twist(s, q) -> (6,)``: the given function, or the constant twist (6,) checked."""
    if callable(twist):
        return twist
    constant = _vector(twist, 6, "twist")

    def twist_fn(s: float, q: np.ndarray) -> np.ndarray:
        return constant

    return twist_fn


class _ControlField:
    """The integrand of ``follow``: object-velocity control (eqs. 49-50) of the twist per unit
    of progress, the speed ds/dt with its time scaling, and y' = [dq/ds, |ω|, τ'] for the state
    y = [q (n_q), the accumulated rotation angle (rad), the delay τ (s)].

    The last control result is kept (``control``): the solver, the events and the samples ask
    for the same (s, q) several times.
    """

    def __init__(
        self,
        kin: VelocityKinematics,
        twist_fn: Callable[[float, np.ndarray], np.ndarray],
        speed: float,
        bounds: np.ndarray | None,
    ) -> None:
        self.kin = kin
        self.twist_fn = twist_fn
        self.speed = speed
        self.bounds = bounds
        self.n_q = kin.system.n_q
        self._key: tuple[float, bytes] | None = None
        self._result: CertifiedRates | ObjectVelocityResult | None = None

    def control(self, s: float, q: np.ndarray) -> CertifiedRates | ObjectVelocityResult:
        """Object-velocity control of the twist at (s, q) (n_q,) (``_control``)."""
        key = (s, q.tobytes())
        if self._key != key:
            v = _vector(self.twist_fn(s, q), 6, "twist(s, q)")
            self._key, self._result = key, _control(self.kin, q, v)
        return self._result  # type: ignore[return-value]

    def rate(self, result: CertifiedRates | ObjectVelocityResult) -> float:
        """ds/dt at a configuration: the nominal speed unless a joint holds it back, as a
        smooth minimum (``TIME_SCALING_POWER``)."""
        speed = self.speed
        if self.bounds is None:
            return speed
        # 1/ds/dt = (1/speed^p + Σ_j (|θ'_j| / limit_j)^p)^(1/p) >= every term: smooth in q
        # (a kinked min would spoil the integrator's accuracy) and exactly the nominal speed
        # when every joint is far from its limit (the terms vanish against 1/speed^p)
        ratios = np.abs(result.theta_dot) * (speed / self.bounds)  # |θ̇_j| / limit_j at speed
        p = TIME_SCALING_POWER
        return speed / float(np.sum(ratios**p) + 1.0) ** (1.0 / p)

    def rhs(self, s: float, y: np.ndarray) -> np.ndarray:
        """y' = [dq/ds, |ω|, 1/(ds/dt) - 1/speed] at (s, y)."""
        result = self.control(s, y[: self.n_q])
        out = np.empty(self.n_q + 2)
        out[: self.n_q] = result.q_dot
        out[self.n_q] = np.linalg.norm(result.v_object[3:])
        out[self.n_q + 1] = 1.0 / self.rate(result) - 1.0 / self.speed
        return out

    def achievable_margin(self, s: float, y: np.ndarray) -> float:
        """1 - (eq. 50 residual) / tolerance where the control is least squares, else 1."""
        result = self.control(s, y[: self.n_q])
        return 1.0 - result.residual / result.tolerance if not result.full_rank else 1.0


@dataclass(frozen=True)
class _Finisher:
    """What ``follow`` needs to turn samples into a ``Trajectory`` (``finish``)."""

    kin: VelocityKinematics
    field: _ControlField
    project: str

    def finish(
        self,
        status: Status,
        limit: Limit | None,
        message: str,
        s: np.ndarray,
        Y: np.ndarray,
        n_steps: int = 0,
        nfev: int = 0,
        solution: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> Trajectory:
        """The trajectory of the states Y (k, n_q + 2) at the progress values s (k,), with its
        dense path when the solver's dense output ``solution`` is given."""
        field = self.field
        trajectory = _trajectory(
            self.kin,
            status,
            limit,
            message,
            s,
            Y,
            n_steps,
            nfev,
            field.control,
            self.project,
            field.speed,
            field.rate,
        )
        if solution is None or len(s) < 2:
            return trajectory
        path = DensePath(
            knots=np.asarray(s, dtype=float),
            speed=field.speed,
            samples=trajectory.q,
            system=self.kin.system,
            solution=solution,
            field=lambda sk, qk: field.control(sk, qk).q_dot,
            project=self.project,
        )
        return dataclasses.replace(trajectory, path=path)


def _stopped_at_start(
    field: _ControlField, q0: np.ndarray, limits: Sequence[Limit]
) -> tuple[Status, Limit | None, str] | None:
    """(status, limit, message) when the motion cannot start at q0: the twist is not
    achievable (eq. 50), a limit is crossed, or a limit on its boundary is crossed at once
    (probed ``START_PROBE`` along the motion); None when it can."""
    start = field.control(0.0, q0)
    if not start.achievable:
        message = f"eq. 50 residual {start.residual:.3g} > {start.tolerance:.3g} at the start"
        return Status.NOT_ACHIEVABLE, None, message
    probe = q0 + START_PROBE * start.q_dot / max(float(np.abs(start.q_dot).max()), 1e-300)
    for limit in limits:
        value = float(limit.margin(q0))
        if value < -START_MARGIN_TOL:
            message = f"{limit.name} is crossed at the start (margin {value:.3g})"
            return Status.LIMIT_AT_START, limit, message
        # On its boundary (to rounding) and about to be crossed: no sign change for the
        # event to see, so it ends the motion here (the caller may jump first).
        if value <= START_MARGIN_TOL and float(limit.margin(probe)) < value - START_DESCENT:
            message = f"{limit.name} is on its boundary and the motion crosses it"
            return Status.LIMIT, limit, message
    return None


def _events(
    field: _ControlField, limits: Sequence[Limit], goal_angle: float | None, n_q: int
) -> tuple[list[Callable[[float, np.ndarray], float]], list[Limit | Status]]:
    """The solver's terminal events and what each one ends the motion with: every limit's
    margin (plus ``EVENT_SLACK``; the limit), the goal angle (``Status.GOAL_ANGLE``), and the
    achievability of the twist (``Status.NOT_ACHIEVABLE``)."""
    events: list[Callable[[float, np.ndarray], float]] = []
    enders: list[Limit | Status] = []
    for limit in limits:
        events.append(_terminal(lambda s, y, f=limit.margin: float(f(y[:n_q])) + EVENT_SLACK))
        enders.append(limit)
    if goal_angle is not None:
        events.append(_terminal(lambda s, y: goal_angle - y[n_q]))
        enders.append(Status.GOAL_ANGLE)
    events.append(_terminal(lambda s, y: field.achievable_margin(s, y)))
    enders.append(Status.NOT_ACHIEVABLE)
    return events, enders


def _samples(
    sol: scipy.optimize.OptimizeResult,
    samples: int | SampleDensity | Sequence[float] | None,
    y0: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The progress values (k,) and states (k, n_q + 2) asked for by ``samples`` (as
    ``follow``) from ``solve_ivp``'s result ``sol`` (with its dense output), the start as
    given and the end as the solver left it."""
    s_last = float(sol.t[-1])
    if samples is None:
        return sol.t, sol.y.T
    if isinstance(samples, SampleDensity):
        count = max(samples.at_least, math.ceil(samples.per_unit * s_last) + 1)
        s_samples = np.linspace(0.0, s_last, count)
    elif isinstance(samples, int | np.integer):
        if samples < 2:
            raise ValueError(f"samples: expected at least 2, got {samples}")
        s_samples = np.linspace(0.0, s_last, int(samples))
    else:
        s_samples = np.asarray(samples, dtype=float).ravel()
        s_samples = np.r_[s_samples[(s_samples >= 0) & (s_samples < s_last)], s_last]
    Y = sol.sol(s_samples).T
    Y[0] = y0  # the start exactly as given
    Y[-1] = sol.y[:, -1]  # the end state exactly as the solver (and the event) left it
    return s_samples, Y


#: The step of the differences that give d²q/ds² along a path (``DensePath``), in the path's
#: parameter (radian-equivalents): the truncation error is ~ step² |q⁗| / 6, the rounding of
#: the dense output (~ ``INTEGRATION_ATOL``) divided by the step stays below 1e-9.
PATH_DIFFERENCE_STEP = 1e-4


@dataclass(frozen=True, eq=False)
class DensePath:
    """The geometric path of a velocity segment between its samples: q(s), dq/ds, d²q/ds².

    q(s) is the ODE solver's dense output (DOP853's 7th-order interpolant) of the integration
    in progress s that produced the samples, with the same projection rule (Gauss-Newton onto
    the closure manifold where the drift exceeds ``DRIFT_TOL``, ``project``); at a sample's
    s it is that sample exactly. dq/ds is the velocity-control field at q(s) (object-velocity
    control of the goal's twist per unit of progress: it satisfies eq. 45), and d²q/ds² its
    central difference along the path (one-sided at the ends: the goal's twist may change
    beyond them), step ``PATH_DIFFERENCE_STEP`` (at most a quarter of the path).

    Attributes
    ----------
    knots : (k,)
        s at the segment's samples, from 0 (radian-equivalents).
    speed
        The goal's nominal ds/dt (per s): how fast velocity control meant to move.
    samples : (k, n_q)
        The samples' configurations.
    """

    knots: np.ndarray
    speed: float
    samples: np.ndarray
    system: GraspedSystem
    solution: Callable[[np.ndarray], np.ndarray]
    field: Callable[[float, np.ndarray], np.ndarray]
    project: str = "auto"

    @property
    def length(self) -> float:
        """The path's range of s (radian-equivalents)."""
        return float(self.knots[-1] - self.knots[0])

    def head(self, k: int) -> DensePath:
        """The path of the first ``k + 1`` samples."""
        if not 1 <= k < len(self.knots):
            raise ValueError(f"k: expected 1 <= k < {len(self.knots)}, got {k}")
        return dataclasses.replace(self, knots=self.knots[: k + 1], samples=self.samples[: k + 1])

    def configuration(self, s: float) -> np.ndarray:
        """q(s) (n_q,), s in [knots[0], knots[-1]] (clipped)."""
        s = min(max(float(s), float(self.knots[0])), float(self.knots[-1]))
        k = int(np.searchsorted(self.knots, s))
        if k < len(self.knots) and self.knots[k] == s:
            return self.samples[k].copy()
        q = np.asarray(self.solution(s), dtype=float)[: self.system.n_q]
        if self.project == "always" or (
            self.project == "auto"
            and np.abs(self.system.closure_compiled(q)[0]).max(initial=0.0) > DRIFT_TOL
        ):
            q = project_to_closure(self.system, q)[0]
        return q

    def __call__(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """q, dq/ds and d²q/ds² at the values s (m,) of the path's range; (m, n_q) each."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        lo, hi = float(self.knots[0]), float(self.knots[-1])
        step = min(PATH_DIFFERENCE_STEP, 0.25 * (hi - lo))
        n_q = self.system.n_q
        Q, D, A = (np.empty((s.size, n_q)) for _ in range(3))

        def rate(x: float) -> np.ndarray:
            return np.asarray(self.field(x, self.configuration(x)), dtype=float)

        for k, x in enumerate(s):
            Q[k] = self.configuration(x)
            D[k] = np.asarray(self.field(min(max(x, lo), hi), Q[k]), dtype=float)
            if step <= 0:
                A[k] = 0.0
            elif x - step < lo:
                A[k] = (-3 * D[k] + 4 * rate(x + step) - rate(x + 2 * step)) / (2 * step)
            elif x + step > hi:
                A[k] = (3 * D[k] - 4 * rate(x - step) + rate(x - 2 * step)) / (2 * step)
            else:
                A[k] = (rate(x + step) - rate(x - step)) / (2 * step)
        return Q, D, A


def _terminal(fn: Callable[[float, np.ndarray], float]) -> Callable[[float, np.ndarray], float]:
    fn.terminal = True  # type: ignore[attr-defined]
    fn.direction = -1  # type: ignore[attr-defined]
    return fn


def project_to_closure(system: GraspedSystem, q: np.ndarray) -> tuple[np.ndarray, float, int]:
    """Gauss-Newton onto the closure manifold (eq. 35) with minimum-norm steps.

    Returns
    -------
    q : (n_q,)
        The projected configuration.
    residual : float
        Largest entry of the closure residual there (m or rad).
    iterations : int
        Steps taken (at most ``CLOSURE_PROJECTION_ITERATIONS``).
    """
    q = _vector(q, system.n_q, "q").copy()
    closure = system.closure_compiled
    r, J = closure(q)
    for k in range(CLOSURE_PROJECTION_ITERATIONS):
        if np.abs(r).max(initial=0.0) < PROJECTION_TOL:
            return q, float(np.abs(r).max(initial=0.0)), k
        q -= np.linalg.lstsq(J, r, rcond=RANK_RTOL)[0]
        r, J = closure(q)
    return q, float(np.abs(r).max(initial=0.0)), CLOSURE_PROJECTION_ITERATIONS


def _trajectory(kin, status, limit, message, s, Y, n_steps, nfev, control, project, speed, rate):
    system = kin.system
    n_q = system.n_q
    Q = np.array(Y[:, :n_q])
    closure = system.closure_compiled
    before = np.array([np.abs(closure(q)[0]).max(initial=0.0) for q in Q])
    projected = False
    after = before.copy()
    for k, q in enumerate(Q):
        if project == "always" or (project == "auto" and before[k] > DRIFT_TOL):
            Q[k], after[k], _ = project_to_closure(system, q)
            projected = True
    s = np.asarray(s, dtype=float)
    results = [control(float(sk), q) for sk, q in zip(s, Q, strict=True)]
    speeds = np.array([rate(r) for r in results])
    return Trajectory(
        t=s / speed + np.asarray(Y[:, n_q + 1], dtype=float),
        s=s,
        speed=speeds,
        q=Q,
        theta_dot=np.array([r.theta_dot for r in results]) * speeds[:, None],
        q_dot=np.array([r.q_dot for r in results]) * speeds[:, None],
        T_PO=np.array([kin.object_pose(q)[0] for q in Q]),
        rotation_angle=np.asarray(Y[:, n_q], dtype=float),
        closure_before=before,
        closure_after=after,
        projected=projected,
        status=status,
        limit=limit,
        n_steps=n_steps,
        nfev=nfev,
        max_twist_residual=max(r.residual for r in results),
        message=str(message),
    )
