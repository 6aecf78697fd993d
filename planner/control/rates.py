"""Kinematics-based velocity control at one configuration (paper §3.3.3).

* **object-velocity control** (eqs. 49-50): for a wanted object body velocity ``v`` solve
  ``v = J~_eri [θ̇_i; ṽ_cri]`` finger by finger (``GraspedSystem.reduced_extended_jacobian``),
  then ``ṽ_ci = B_i ṽ_cri`` (``virtual_joint_basis``) and ``φ̇_i`` by the contact equations
  (``models.contact.contact_equations``);
* **contact-velocity control** (eq. 38): for wanted contact velocities ``ṽ_c`` solve
  ``J~_c ṽ_c = J_f θ̇`` for θ̇ (``GraspedSystem.contact_closure_matrices``), then φ̇ as above.

Least squares mixes units: the residual of eq. 50 is the Euclidean norm of a twist (m/s and
rad/s together) and the minimum-norm solution the Euclidean norm of [θ̇_i; ṽ_cri] (m/s or
rad/s per joint, rad/s per virtual joint). Where that matters, scale the problem first.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    CONTACT_RESIDUAL_RTOL,
    RANK_RTOL,
    RATES_CONDITION_MAX,
    TWIST_RESIDUAL_RTOL,
    VELOCITY_ATOL,
)
from hyperjump.planner.control.kinematics import VelocityKinematics, as_vector, velocity_kinematics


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
    q = as_vector(q, system.n_q, "q")
    v = as_vector(v_object, 6, "v_object")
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


def integrator_rates(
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
    q = as_vector(q, system.n_q, "q")
    m = system.m
    v_c = np.asarray(v_contacts, dtype=float)
    if v_c.shape == (m, 6):
        v_c = v_c.ravel()
    v_c = as_vector(v_c, 6 * m, "v_contacts")
    J_c, J_f, J_e1 = kin.closure_matrices(q)
    b = J_c @ v_c
    ((theta_dot, rank),) = _min_norm_solutions([J_f], b)
    n1 = kin.n_joints[0]
    if v_object is not None:
        v_wanted = as_vector(v_object, 6, "v_object")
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
