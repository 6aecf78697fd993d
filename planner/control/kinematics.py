"""The compiled kinematics of velocity control (eq. 50 in one call, ``_eq50_rates``) per system,
and the Gauss-Newton projection of a drifted configuration back onto the closure manifold."""

from __future__ import annotations

import math
import weakref
from functools import cached_property

import casadi as ca
import numpy as np

from hyperjump.models.compiled import CompiledFunction
from hyperjump.models.contact import contact_equations
from hyperjump.models.contact_types import virtual_joint_basis
from hyperjump.models.system import GraspedSystem
from hyperjump.models.tolerances import (
    CLOSURE_PROJECTION_ITERATIONS,
    PROJECTION_TOL,
    RANK_RTOL,
)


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


def as_vector(value, size: int, name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected finite numbers, got {array.tolist()}")
    return array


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
    q = as_vector(q, system.n_q, "q").copy()
    closure = system.closure_compiled
    r, J = closure(q)
    for k in range(CLOSURE_PROJECTION_ITERATIONS):
        if np.abs(r).max(initial=0.0) < PROJECTION_TOL:
            return q, float(np.abs(r).max(initial=0.0)), k
        q -= np.linalg.lstsq(J, r, rcond=RANK_RTOL)[0]
        r, J = closure(q)
    return q, float(np.abs(r).max(initial=0.0)), CLOSURE_PROJECTION_ITERATIONS
