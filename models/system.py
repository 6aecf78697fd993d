"""The fingers-plus-object system as one closed virtual chain (paper §3.1, §3.3).

Frames: P the palm, O the object, F_i the body frame of fingertip i. Finger i is a chain
``T_PFi(θ_i)``; contact i a virtual 5-DOF chain ``T_FiO(φ_i)`` (Theorem 1); together the
*extended finger* ``T_ei = T_PFi T_FiO`` (eq. 30), the pose of the object in the palm as
seen through finger i. The Fundamental Theorem (eq. 35) says T_e1 = ... = T_em.

State layout (fixed, pinned by a test): ``q = [θ_1; φ_1; θ_2; φ_2; …; θ_m; φ_m]`` with
``φ_i = [u_oi; u_fi; ψ_i]`` (correction B).

Closure residual (eq. 35): for i = 2..m, ``E_i = T_e1^{-1} T_ei`` and
``r_i = [d(E_i); 2 sin(θ_i/2) a_i]`` (metres; the doubled vector part of E_i's rotation
quaternion, radians to first order, zero only when the rotation is the identity). At a
closed configuration its Jacobian equals eq. 36, ``dr_i = J_ei q̇_i - J_e1 q̇_1``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
import scipy.linalg

from hyperjump.models import se3
from hyperjump.models.chain import Chain
from hyperjump.models.compiled import CompiledFunction, compile_cached, structure_digest
from hyperjump.models.contact import contact_kinematics
from hyperjump.models.contact_types import ContactType, constraint_rows, virtual_joint_basis
from hyperjump.models.surface import ParametricSurface
from hyperjump.models.symbolic import as_column, as_matrix, numeric_or_symbolic
from hyperjump.models.validation import numerical_rank

#: Floor of 1 + trace(R) in the rotation residual (dimensionless): it keeps the residual finite
#: at a half-turn error, where its magnitude is 2 whatever the floor.
_HALF_TURN_FLOOR = 1e-12

#: Configurations per call of ``GraspedSystem.pose_batch_compiled`` (count).
POSE_BATCH = 64


def _pose_error(E: Any) -> list[Any]:
    """How far E in SE(3) is from the identity: [d (m); 2 sin(θ/2) a (rad to first order)].

    The rotational part is the vector part of E's unit quaternion, doubled: ``2 vee(R) /
    sqrt(1 + tr R)``. It vanishes only at θ = 0 (not at θ = π, as vee(R) = sin θ a would: a
    body turned by a half turn about a symmetry axis of its surface would close such a chain
    too), and to first order it equals θ a, so its Jacobian at closure is that of eq. 36.
    """
    R = E[:3, :3]
    w2 = ca.fmax(1 + ca.trace(R), _HALF_TURN_FLOOR)
    return [E[:3, 3], 2 * se3.vee(R) / ca.sqrt(w2)]


@dataclass(frozen=True)
class Finger:
    """A finger: a chain from the palm to the fingertip body frame, and the fingertip surface.

    Parameters
    ----------
    name
        Unique within the hand (``f1``, ``thumb``, ...).
    chain
        ``T_PF(θ)``: palm -> fingertip body frame.
    tip
        The fingertip surface, in the fingertip body frame.
    """

    name: str
    chain: Chain
    tip: ParametricSurface

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"finger name: expected a non-empty string, got {self.name!r}")
        if not isinstance(self.chain, Chain):
            raise ValueError(
                f"{self.name}.chain: expected a Chain, got {type(self.chain).__name__}"
            )
        if not isinstance(self.tip, ParametricSurface):
            raise ValueError(f"{self.name}.tip: expected a surface, got {type(self.tip).__name__}")

    @property
    def n_joints(self) -> int:
        """Number of physical joints n_i."""
        return self.chain.n_joints


@dataclass(frozen=True)
class KinematicDetermination:
    """The rank test of eq. 45 for the contact velocities.

    Attributes
    ----------
    rank
        rank([J~_c; Q~]).
    n_contact_velocities
        6m, the number of contact-velocity components.
    rank_closure
        rank(J~_c); below 6(m-1), eq. 38 also constrains θ̇ (§3.3.1).
    """

    rank: int
    n_contact_velocities: int
    rank_closure: int

    @property
    def determined(self) -> bool:
        """True when the contact velocities are kinematically determined (rank = 6m)."""
        return self.rank == self.n_contact_velocities

    @property
    def deficiency(self) -> int:
        """6m - rank: how many contact-velocity directions the kinematics leave free."""
        return self.n_contact_velocities - self.rank


class GraspedSystem:
    """Fingers, their contacts with one object, and the closure of the chain (§3.1).

    Parameters
    ----------
    fingers
        The fingers in contact, in order (finger 1 is the reference of eqs. 38-39).
    object_surface
        The object's surface in the object body frame.
    contact_types
        One type per finger (or one for all), for the physical constraints (eq. 43).
    """

    def __init__(
        self,
        fingers: Sequence[Finger],
        object_surface: ParametricSurface,
        contact_types: ContactType | Sequence[ContactType] = ContactType.POINT_WITH_FRICTION,
    ) -> None:
        self.fingers: tuple[Finger, ...] = tuple(fingers)
        if not self.fingers:
            raise ValueError("fingers: expected at least one finger")
        names = [f.name for f in self.fingers]
        if len(set(names)) != len(names):
            raise ValueError(f"fingers: expected unique names, got {names}")
        if not isinstance(object_surface, ParametricSurface):
            raise ValueError(
                f"object_surface: expected a surface, got {type(object_surface).__name__}"
            )
        self.object_surface = object_surface
        if isinstance(contact_types, ContactType):
            contact_types = [contact_types] * len(self.fingers)
        self.contact_types: tuple[ContactType, ...] = tuple(contact_types)
        if len(self.contact_types) != len(self.fingers) or not all(
            isinstance(c, ContactType) for c in self.contact_types
        ):
            raise ValueError(
                f"contact_types: expected {len(self.fingers)} ContactType values, "
                f"got {list(contact_types)}"
            )
        self._subsystems: dict[tuple, GraspedSystem] = {}
        sizes = [f.n_joints + 5 for f in self.fingers]
        self._offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)

    # ------------------------------------------------------------------ layout
    @property
    def m(self) -> int:
        """Number of fingers."""
        return len(self.fingers)

    @property
    def n_q(self) -> int:
        """Length of the configuration q = [θ_1; φ_1; …; θ_m; φ_m]."""
        return int(self._offsets[-1])

    def theta_slice(self, i: int) -> slice:
        """Where θ_i sits in q."""
        start = int(self._offsets[i])
        return slice(start, start + self.fingers[i].n_joints)

    def phi_slice(self, i: int) -> slice:
        """Where φ_i = [u_oi; u_fi; ψ_i] sits in q."""
        end = int(self._offsets[i + 1])
        return slice(end - 5, end)

    def finger_slice(self, i: int) -> slice:
        """Where [θ_i; φ_i] sits in q."""
        return slice(int(self._offsets[i]), int(self._offsets[i + 1]))

    @cached_property
    def theta_index(self) -> np.ndarray:
        """Where every joint value sits in q: θ = q[theta_index], shape (Σ n_i,) (finger order)."""
        return np.concatenate([np.arange(self.n_q)[self.theta_slice(i)] for i in range(self.m)])

    @cached_property
    def phi_index(self) -> np.ndarray:
        """Where every contact coordinate sits in q: [φ_1; …; φ_m] = q[phi_index], (5m,)."""
        return np.concatenate([np.arange(self.n_q)[self.phi_slice(i)] for i in range(self.m)])

    def join(self, thetas: Sequence[Any], phis: Sequence[Any]) -> np.ndarray:
        """Assemble q from per-finger θ_i (n_i,) and φ_i (5,). Returns shape (n_q,)."""
        if len(thetas) != self.m or len(phis) != self.m:
            raise ValueError(f"expected {self.m} theta and {self.m} phi vectors")
        q = np.empty(self.n_q)
        for i in range(self.m):
            theta = np.asarray(thetas[i], dtype=float).ravel()
            phi = np.asarray(phis[i], dtype=float).ravel()
            if theta.size != self.fingers[i].n_joints or phi.size != 5:
                raise ValueError(
                    f"{self.fingers[i].name}: expected theta ({self.fingers[i].n_joints},) "
                    f"and phi (5,), got {theta.shape} and {phi.shape}"
                )
            q[self.theta_slice(i)] = theta
            q[self.phi_slice(i)] = phi
        return q

    def _q(self, q: Any) -> Any:
        return as_column(q, self.n_q, "q")

    # ------------------------------------------------------------------ per finger
    def _finger_kinematics(self, q: Any, i: int) -> tuple[Any, Any, Any, Any, Any]:
        """(T_PF, J_f, T_FO, T_co, J~) of finger i (CasADi values)."""
        q = self._q(q)
        finger = self.fingers[i]
        theta = q[self.theta_slice(i)]
        T_PF = finger.chain.forward(theta)
        J_f = finger.chain.jacobian(theta)
        T_FO, T_co, J_tilde = contact_kinematics(
            self.object_surface, finger.tip, q[self.phi_slice(i)]
        )
        return T_PF, J_f, T_FO, T_co, J_tilde

    @numeric_or_symbolic
    def extended_transform(self, q: Any, i: int) -> Any:
        """T_ei = T_PFi(θ_i) T_FiO(φ_i) (eq. 30): palm -> object through finger i, (4, 4)."""
        T_PF, _, T_FO, _, _ = self._finger_kinematics(q, i)
        return ca.mtimes(T_PF, T_FO)

    @numeric_or_symbolic(matrix=True)
    def extended_jacobian(self, q: Any, i: int) -> Any:
        """J_ei = [γ2(T_ci) J_fi, J_ci] (eq. 32), J_ci = γ2(T_coi^{-1}) J~_i (eq. 29).

        ``γ1(T_ei^{-1} dT_ei/dt) = J_ei [θ̇_i; φ̇_i]`` (eq. 31); shape (6, n_i + 5).
        """
        _, J_f, T_FO, T_co, J_tilde = self._finger_kinematics(q, i)
        return ca.horzcat(
            ca.mtimes(se3.gamma2(T_FO), J_f),
            ca.mtimes(se3.gamma2(se3.inverse(T_co)), J_tilde),
        )

    @numeric_or_symbolic(matrix=True)
    def extended_jacobian_tilde(self, q: Any, i: int) -> Any:
        """J~_ei = [γ2(T_ci) J_fi, γ2(T_coi^{-1})] (eq. 34): for [θ̇_i; ṽ_ci], shape (6, n_i + 6)."""
        _, J_f, T_FO, T_co, _ = self._finger_kinematics(q, i)
        return ca.horzcat(ca.mtimes(se3.gamma2(T_FO), J_f), se3.gamma2(se3.inverse(T_co)))

    @numeric_or_symbolic
    def object_pose(self, q: Any) -> Any:
        """T_PO, the object's pose in the palm, read through finger 1 (T_e1), (4, 4)."""
        return self.extended_transform(q, 0)

    @numeric_or_symbolic
    def contact_frame(self, q: Any, i: int) -> Any:
        """T_PCoi: the object contact frame of contact i (origin at the contact, z the object's
        outward normal) in the palm frame, (4, 4)."""
        T_PF, _, T_FO, T_co, _ = self._finger_kinematics(q, i)
        return ca.mtimes([T_PF, T_FO, T_co])

    # ------------------------------------------------------------------ closure
    @numeric_or_symbolic
    def closure_residual(self, q: Any) -> Any:
        """The closure residual of eq. 35, shape (6(m-1),) (m and rad); zero iff closed."""
        T_e1_inv = se3.inverse(self.extended_transform(q, 0))
        parts = []
        for i in range(1, self.m):
            E = ca.mtimes(T_e1_inv, self.extended_transform(q, i))
            parts += _pose_error(E)
        return ca.vertcat(*parts) if parts else ca.DM.zeros(0, 1)

    @numeric_or_symbolic
    def closure_error(self, q: Any) -> Any:
        """Per finger i = 2..m, log(T_e1^{-1} T_ei) (m, rad), shape (6(m-1),): for reports."""
        T_e1_inv = se3.inverse(self.extended_transform(q, 0))
        parts = [
            se3.log(ca.mtimes(T_e1_inv, self.extended_transform(q, i))) for i in range(1, self.m)
        ]
        return ca.vertcat(*parts) if parts else ca.DM.zeros(0, 1)

    @numeric_or_symbolic(matrix=True)
    def closure_velocity_jacobian(self, q: Any) -> Any:
        """Eq. 36 as one matrix: row block i-1 is [-J_e1, 0, …, J_ei, …], (6(m-1), n_q).

        Equal to the Jacobian of ``closure_residual`` at every closed configuration.
        """
        J_e1 = self.extended_jacobian(q, 0)
        rows = []
        for i in range(1, self.m):
            blocks = [ca.DM.zeros(6, f.n_joints + 5) for f in self.fingers]
            blocks[0] = -J_e1
            blocks[i] = self.extended_jacobian(q, i)
            rows.append(ca.horzcat(*blocks))
        return ca.vertcat(*rows) if rows else ca.DM.zeros(0, self.n_q)

    @cached_property
    def _closure_function(self) -> ca.Function:
        q = ca.SX.sym("q", self.n_q)
        r = self.closure_residual(q)
        return ca.Function("closure", [q], [r, ca.jacobian(r, q)], ["q"], ["r", "dr_dq"])

    @numeric_or_symbolic(matrix=True)
    def closure_jacobian(self, q: Any) -> Any:
        """The exact Jacobian of ``closure_residual`` (CasADi AD), shape (6(m-1), n_q)."""
        return self._closure_function(self._q(q))[1]

    @cached_property
    def structure_key(self) -> str:
        """What every kernel of the system is built from (the object surface; each finger's
        chain and tip; the contact types): the key of their compiled libraries, so that a fresh
        process loads them without building an expression (``models.compiled.compile_cached``)."""
        fingers = tuple((f.chain.structure_key, f.tip.structure_key) for f in self.fingers)
        types = tuple(c.name for c in self.contact_types)
        return structure_digest(self.object_surface.structure_key, fingers, types)

    def compile(self, name: str, build: Any, *extra: object) -> CompiledFunction:
        """``compile_cached`` under this system's structure key (plus ``extra`` parts): the one
        route by which the system's kernels, and the planners' kernels of it, are compiled."""
        key = structure_digest(self.structure_key, *extra) if extra else self.structure_key
        return compile_cached(name, key, build)

    @cached_property
    def closure_compiled(self) -> CompiledFunction:
        """Compiled q -> (r (6(m-1),), dr/dq (6(m-1), n_q)): the hot path for OMPL and Newton."""
        return self.compile("closure", lambda: self._closure_function)

    @numeric_or_symbolic
    def pose_residual(self, q: Any, T_PO: Any) -> Any:
        """Closure of every finger onto a given object pose: for each finger i,
        ``E_i = T_PO^{-1} T_ei`` and ``[d(E_i); 2 sin(θ_i/2) a_i]``, shape (6m,) (m, rad).

        Zero iff every extended finger reaches the object at ``T_PO`` (eq. 35 with the
        object held still, as during a hyperspace jump); the rotational part as in
        ``closure_residual``.
        """
        T_OP = se3.inverse(as_matrix(T_PO, (4, 4), "T_PO"))
        parts = []
        for i in range(self.m):
            E = ca.mtimes(T_OP, self.extended_transform(q, i))
            parts += _pose_error(E)
        return ca.vertcat(*parts)

    @cached_property
    def pose_compiled(self) -> CompiledFunction:
        """Compiled (q, vec(T_PO)) -> (pose residual (6m,), its Jacobian in q (6m, n_q)).

        ``vec(T_PO)`` is the 4x4 pose flattened column by column (``T.ravel(order="F")``).
        """

        def build() -> ca.Function:
            q = ca.SX.sym("q", self.n_q)
            T = ca.SX.sym("T_PO", 16)
            r = self.pose_residual(q, ca.reshape(T, 4, 4))
            return ca.Function("pose", [q, T], [r, ca.jacobian(r, q)])

        return self.compile("pose", build)

    @cached_property
    def pose_batch_compiled(self) -> CompiledFunction:
        """``pose_compiled`` at ``POSE_BATCH`` configurations in one call (CasADi's map):
        (Q (n_q, B) column-major, vec(T_PO) shared) -> (residuals (6m, B), Jacobians
        (6m, n_q B), sample b in columns b n_q … (b+1) n_q - 1)."""

        def build() -> ca.Function:
            q = ca.SX.sym("q", self.n_q)
            T = ca.SX.sym("T_PO", 16)
            r = self.pose_residual(q, ca.reshape(T, 4, 4))
            single = ca.Function("pose", [q, T], [r, ca.jacobian(r, q)])
            return single.map("pose_batch", "serial", POSE_BATCH, [1], [])

        return self.compile("pose_batch", build, POSE_BATCH)

    # ------------------------------------------------------------------ eqs. 38-39
    @numeric_or_symbolic
    def contact_closure_matrices(self, q: Any) -> tuple[Any, Any]:
        """J~_c and J_f of eqs. 38-39, with the corrected diagonal blocks (correction 4).

        ``J~_c ṽ_c = J_f θ̇``; row block i-1 (i = 2..m), written in C_bfi:

        * J~_c: γ2(T_c1o^{-1} T_ci^{-1}) in column block 1, -γ2(T_cio^{-1} T_ci^{-1}) in block i;
        * J_f: -γ2(T_f1^{-1} T_fi) J_f1 in block 1, J_fi in block i.

        Returns
        -------
        J_tilde_c : shape (6(m-1), 6m)
        J_f : shape (6(m-1), Σ n_i)
        """
        kin = [self._finger_kinematics(q, i) for i in range(self.m)]
        T_PF1, J_f1, _, T_co1, _ = kin[0]
        n = [f.n_joints for f in self.fingers]
        Jc_rows, Jf_rows = [], []
        for i in range(1, self.m):
            T_PF, J_fi, T_FO, T_co, _ = kin[i]
            T_c_inv = se3.inverse(T_FO)
            Jc_blocks = [ca.DM.zeros(6, 6) for _ in range(self.m)]
            Jc_blocks[0] = se3.gamma2(ca.mtimes(se3.inverse(T_co1), T_c_inv))
            Jc_blocks[i] = -se3.gamma2(ca.mtimes(se3.inverse(T_co), T_c_inv))
            Jf_blocks = [ca.DM.zeros(6, n[k]) for k in range(self.m)]
            Jf_blocks[0] = -ca.mtimes(se3.gamma2(ca.mtimes(se3.inverse(T_PF1), T_PF)), J_f1)
            Jf_blocks[i] = J_fi
            Jc_rows.append(ca.horzcat(*Jc_blocks))
            Jf_rows.append(ca.horzcat(*Jf_blocks))
        if not Jc_rows:
            return ca.DM.zeros(0, 6 * self.m), ca.DM.zeros(0, sum(n))
        return ca.vertcat(*Jc_rows), ca.vertcat(*Jf_rows)

    @cached_property
    def contact_closure_compiled(self) -> CompiledFunction:
        """Compiled q -> (J~_c, J_f) of eqs. 38-39 (``contact_closure_matrices``)."""

        def build() -> ca.Function:
            q = ca.SX.sym("q", self.n_q)
            return ca.Function("contact_closure", [q], list(self.contact_closure_matrices(q)))

        return self.compile("contact_closure", build)

    @cached_property
    def extended_compiled(self) -> CompiledFunction:
        """Compiled q -> [T_e1, …, T_em] (4, 4m): every extended finger's object pose (eq. 30)."""

        def build() -> ca.Function:
            q = ca.SX.sym("q", self.n_q)
            poses = [self.extended_transform(q, i) for i in range(self.m)]
            return ca.Function("extended", [q], [ca.horzcat(*poses)])

        return self.compile("extended", build)

    # ------------------------------------------------------------------ eqs. 43-50
    def physical_constraints(self, maintain_contact: bool = True) -> np.ndarray:
        """Q~ = diag(Q~_1, …, Q~_m) of eq. 44 (with the v_z rows when ``maintain_contact``).

        Returns
        -------
        numpy.ndarray, shape (Σ k_i, 6m)
        """
        return scipy.linalg.block_diag(
            *[constraint_rows(c, maintain_contact) for c in self.contact_types]
        )

    @numeric_or_symbolic
    def physical_residual(self, q: Any, q_dot: Any) -> Any:
        """The physical constraints of eq. 45 along a motion: Q~_i ṽ_ci with ṽ_ci = J~_i φ̇_i
        (eqs. 27, 43), stacked over the contacts (rows of each type without v_z, which J~
        keeps at zero identically). Zero for a motion that respects every contact type
        (m/s, rad/s)."""
        q, q_dot = self._q(q), as_column(q_dot, self.n_q, "q_dot")
        rows = []
        for i, finger in enumerate(self.fingers):
            J_tilde = contact_kinematics(self.object_surface, finger.tip, q[self.phi_slice(i)])[2]
            Q = ca.DM(constraint_rows(self.contact_types[i], maintain_contact=False))
            if Q.shape[0]:
                rows.append(ca.mtimes([Q, J_tilde, q_dot[self.phi_slice(i)]]))
        return ca.vertcat(*rows) if rows else ca.DM.zeros(0, 1)

    @cached_property
    def physical_compiled(self) -> CompiledFunction:
        """Compiled (q, q̇) -> ``physical_residual`` (the eq. 45 residual of a motion)."""

        def build() -> ca.Function:
            q, q_dot = ca.SX.sym("q", self.n_q), ca.SX.sym("q_dot", self.n_q)
            return ca.Function("physical", [q, q_dot], [self.physical_residual(q, q_dot)])

        return self.compile("physical", build)

    def kinematic_determination(
        self, q: Any, maintain_contact: bool = True
    ) -> KinematicDetermination:
        """The rank test of eq. 45: are the contact velocities kinematically determined?

        Parameters
        ----------
        q : shape (n_q,)
            A configuration (numbers).
        maintain_contact
            Include the contact-maintenance rows v_z = 0 (correction 6).
        """
        if self.m == 1:
            J_c = np.zeros((0, 6))
        else:
            J_c, _ = self.contact_closure_compiled(np.asarray(q, dtype=float))
            J_c = J_c.reshape(6 * (self.m - 1), 6 * self.m)
        A = np.vstack([J_c, self.physical_constraints(maintain_contact)])
        return KinematicDetermination(numerical_rank(A), 6 * self.m, numerical_rank(J_c))

    @numeric_or_symbolic(matrix=True)
    def reduced_jacobian(self, q: Any, i: int) -> Any:
        """J~_ri of eq. 46: the object-velocity contribution of contact i's instantaneous
        virtual joints, γ2(T_coi^{-1}) B_i with B_i the basis of eq. 43 (``virtual_joint_basis``).

        Shape (6, k_i): columns in the order of the unconstrained components of ṽ_i.
        """
        _, _, _, T_co, _ = self._finger_kinematics(q, i)
        return ca.mtimes(
            se3.gamma2(se3.inverse(T_co)), ca.DM(virtual_joint_basis(self.contact_types[i]))
        )

    @numeric_or_symbolic(matrix=True)
    def reduced_extended_jacobian(self, q: Any, i: int) -> Any:
        """J~_eri = [γ2(T_ci) J_fi, J~_ri] of eq. 50: v = J~_eri [θ̇_i; ṽ_cri], (6, n_i + k_i).

        v is the object's body velocity relative to the palm, in the object frame.
        """
        _, J_f, T_FO, _, _ = self._finger_kinematics(q, i)
        return ca.horzcat(ca.mtimes(se3.gamma2(T_FO), J_f), self.reduced_jacobian(q, i))

    def subsystem(
        self,
        fingers: Sequence[int],
        contact_types: ContactType | Sequence[ContactType] | None = None,
    ) -> GraspedSystem:
        """The system of a subset of the fingers (e.g. those holding during a jump).

        Built once per (fingers, contact types) and kept: its compiled kernels are reused.
        """
        fingers = tuple(int(i) for i in fingers)
        if contact_types is None:
            types = tuple(self.contact_types[i] for i in fingers)
        elif isinstance(contact_types, ContactType):
            types = (contact_types,) * len(fingers)
        else:
            types = tuple(contact_types)
        key = (fingers, types)
        found = self._subsystems.get(key)
        if found is None:
            chosen = [self.fingers[i] for i in fingers]
            found = self._subsystems[key] = GraspedSystem(chosen, self.object_surface, types)
        return found

    def restrict(self, q: np.ndarray, fingers: Sequence[int]) -> np.ndarray:
        """The part of q that belongs to the given fingers, in the subsystem's layout."""
        q = np.asarray(q, dtype=float)
        return np.concatenate([q[self.finger_slice(i)] for i in fingers])
