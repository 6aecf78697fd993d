"""Open kinematic chains (paper §2.2): forward kinematics (eq. 6), Jacobian (eq. 9), inverse
chain (eq. 10).

A chain is ``T_0n(θ) = B · T_1(θ_1) · … · T_n(θ_n) · E`` with a fixed base B (frame 0 to the
first joint's parent), joint transformations ``T_i(θ_i) = O_i · M_i(θ_i)`` (a fixed origin O_i,
then a rotation about, or a translation along, the joint's unit axis) and a fixed end
transformation E (last joint frame to the chain's end frame, e.g. the fingertip body frame).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from hyperjump.models import se3
from hyperjump.models.compiled import CompiledFunction, compile_cached, structure_digest
from hyperjump.models.pose_solve import solve_pose
from hyperjump.models.symbolic import as_column, numeric_or_symbolic
from hyperjump.models.tolerances import POSE_SOLVE_ITERATIONS, POSE_SOLVE_TOL
from hyperjump.models.validation import check_transform, check_unit_vector


class JointType(enum.Enum):
    """A one-parameter joint: θ is an angle (rad) or a displacement (m)."""

    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"


@dataclass(frozen=True)
class Joint:
    """One joint: ``T_i(θ) = origin · M(θ)``.

    Parameters
    ----------
    kind
        Revolute (θ in rad, rotation about ``axis``) or prismatic (θ in m, along ``axis``).
    axis : shape (3,)
        Unit axis in the joint frame (the frame ``origin`` leads to).
    origin : shape (4, 4)
        Fixed transformation from the previous frame to the joint frame.
    lower, upper
        Joint limits (rad or m); infinite when the joint has none.
    name
        For messages.
    """

    kind: JointType
    axis: np.ndarray
    origin: np.ndarray = field(default_factory=lambda: np.eye(4))
    lower: float = -math.inf
    upper: float = math.inf
    name: str = "joint"

    def __post_init__(self) -> None:
        if not isinstance(self.kind, JointType):
            raise ValueError(f"{self.name}: expected a JointType, got {self.kind!r}")
        object.__setattr__(self, "axis", check_unit_vector(self.axis, f"{self.name}.axis"))
        object.__setattr__(self, "origin", check_transform(self.origin, f"{self.name}.origin"))
        if math.isnan(self.lower) or math.isnan(self.upper) or self.lower > self.upper:
            raise ValueError(
                f"{self.name}: expected lower <= upper, got [{self.lower}, {self.upper}]"
            )

    def transform(self, theta: Any) -> Any:
        """T_i(θ_i) of eq. 6, shape (4, 4)."""
        if self.kind is JointType.REVOLUTE:
            motion = se3.transform(se3.rotation_about(self.axis, theta), ca.DM.zeros(3))
        else:
            motion = se3.transform(ca.DM.eye(3), ca.DM(self.axis) * theta)
        return ca.mtimes(ca.DM(self.origin), motion)

    @property
    def twist(self) -> np.ndarray:
        """γ1(T_i^{-1} dT_i/dθ_i), the joint's unit twist in its own frame, shape (6,).

        With T_i = O_i M_i(θ) the fixed origin cancels: [0; a] for a revolute joint,
        [a; 0] for a prismatic one.
        """
        zero = np.zeros(3)
        if self.kind is JointType.REVOLUTE:
            return np.concatenate([zero, self.axis])
        return np.concatenate([self.axis, zero])


class Chain:
    """An open kinematic chain ``T_0n(θ) = base · T_1(θ_1) ⋯ T_n(θ_n) · end`` (eq. 6).

    Parameters
    ----------
    joints
        The joints, from the base outwards.
    base : shape (4, 4)
        Fixed transformation from the chain's frame 0 (e.g. the palm) to the first joint's
        parent frame.
    end : shape (4, 4)
        Fixed transformation from the last joint frame to the end frame (e.g. the fingertip
        body frame).
    """

    def __init__(
        self,
        joints: Sequence[Joint],
        base: Any = None,
        end: Any = None,
    ) -> None:
        self.joints: tuple[Joint, ...] = tuple(joints)
        for j, joint in enumerate(self.joints):
            if not isinstance(joint, Joint):
                raise ValueError(f"joints[{j}]: expected a Joint, got {type(joint).__name__}")
        self.base = check_transform(np.eye(4) if base is None else base, "base")
        self.end = check_transform(np.eye(4) if end is None else end, "end")

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return len(self.joints)

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits, shape (n,) (rad or m)."""
        return np.array([j.lower for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits, shape (n,) (rad or m)."""
        return np.array([j.upper for j in self.joints])

    def _theta(self, theta: Any) -> Any:
        return as_column(theta, self.n_joints, "theta")

    def _transforms(self, theta: Any) -> list[Any]:
        theta = self._theta(theta)
        return [joint.transform(theta[i]) for i, joint in enumerate(self.joints)]

    @numeric_or_symbolic
    def forward(self, theta: Any) -> Any:
        """T_0n(θ) of eq. 6: the pose of the end frame in frame 0, shape (4, 4)."""
        T = ca.DM(self.base)
        for Ti in self._transforms(theta):
            T = ca.mtimes(T, Ti)
        return ca.mtimes(T, ca.DM(self.end))

    @numeric_or_symbolic(matrix=True)
    def jacobian(self, theta: Any) -> Any:
        """J of eq. 9: γ1(T_0n^{-1} dT_0n/dt) = J θ̇ (body velocity of the end frame).

        Column i is γ2(T_{i+1} ⋯ T_n · end) γ1(T_i^{-1} dT_i/dθ_i).

        Returns
        -------
        shape (6, n)
        """
        transforms = self._transforms(theta)
        columns = []
        outer = ca.DM(self.end)  # T_{i+1} ⋯ T_n · end, built from the tip inwards
        for i in reversed(range(self.n_joints)):
            columns.append(ca.mtimes(se3.gamma2(outer), ca.DM(self.joints[i].twist)))
            outer = ca.mtimes(transforms[i], outer)
        if not columns:
            return ca.DM.zeros(6, 0)
        return ca.horzcat(*reversed(columns))

    @cached_property
    def structure_key(self) -> str:
        """What the chain's kernels are built from (joint kinds, axes and origins, base, end;
        not the limits): the key of their compiled libraries (``compile_cached``)."""
        joints = tuple((j.kind.value, j.axis, j.origin) for j in self.joints)
        return structure_digest(joints, self.base, self.end)

    @cached_property
    def forward_compiled(self) -> CompiledFunction:
        """Compiled θ -> (T_0n (4, 4), J (6, n)): forward kinematics and eq. 9 for hot paths."""

        def build() -> ca.Function:
            theta = ca.SX.sym("theta", self.n_joints)
            return ca.Function("chain", [theta], [self.forward(theta), self.jacobian(theta)])

        return compile_cached("chain", self.structure_key, build)

    @numeric_or_symbolic
    def frames(self, theta: Any) -> Any:
        """Every joint frame and the end frame in frame 0 (eq. 6 partial products):
        ``[base T_1, base T_1 T_2, …, T_0n]``, side by side, shape (4, 4 (n + 1)). The frame
        after joint j carries the links that joint moves."""
        T = ca.DM(self.base)
        out = []
        for Ti in self._transforms(theta):
            T = ca.mtimes(T, Ti)
            out.append(T)
        out.append(ca.mtimes(T, ca.DM(self.end)))
        return ca.horzcat(*out)

    @cached_property
    def frames_compiled(self) -> CompiledFunction:
        """Compiled θ -> ``frames(θ)`` (4, 4 (n + 1)) for hot paths (collision bodies)."""

        def build() -> ca.Function:
            theta = ca.SX.sym("theta", self.n_joints)
            return ca.Function("chain_frames", [theta], [self.frames(theta)])

        return compile_cached("chain_frames", self.structure_key, build)

    def inverse_kinematics(self, T_target: Any, theta0: Any) -> tuple[np.ndarray, float]:
        """θ with T_0n(θ) = T_target (Gauss-Newton on eqs. 6 and 9, ``models.pose_solve``).

        Returns the best θ (n,) found and its remaining pose error (m or rad); the caller
        decides whether that is close enough (``POSE_SOLVE_ACCEPT``).
        """
        kernel = self.forward_compiled
        return solve_pose(
            lambda t: kernel(t)[0],
            lambda t: kernel(t)[1].reshape(6, -1),  # a one-joint Jacobian comes back 1-D
            T_target,
            np.asarray(theta0, dtype=float),
        )

    def inverse_position(
        self, p_target: Any, theta0: Any, tolerance: float = POSE_SOLVE_TOL
    ) -> tuple[np.ndarray, float]:
        """θ with the end frame's origin at ``p_target`` (3,) in frame 0, its orientation free:
        Gauss-Newton with minimum-norm steps on eq. 6's translation and the rows of eq. 9 that
        move it (in frame 0), for chains that cannot reach a whole pose (fewer than six
        joints). Returns the best θ (n,) found and its remaining distance (m), at most
        ``POSE_SOLVE_ITERATIONS`` steps."""
        target = np.asarray(p_target, dtype=float)
        theta = np.array(theta0, dtype=float)
        best, best_error = theta.copy(), math.inf
        for _ in range(POSE_SOLVE_ITERATIONS):
            T, J = self.forward_compiled(theta)
            e = target - T[:3, 3]
            error = float(np.abs(e).max())
            if error < best_error:
                best, best_error = theta.copy(), error
            if error < tolerance:
                break
            J_v = T[:3, :3] @ np.asarray(J).reshape(6, -1)[:3]  # frame-0 point velocity
            theta = theta + np.linalg.lstsq(J_v, e, rcond=None)[0]
        return best, best_error

    @numeric_or_symbolic(matrix=True)
    def inverse_jacobian(self, theta: Any) -> Any:
        """J_n0 = -γ2(T_0n^{-1}) J_0n of eq. 10: the Jacobian of the inverted chain, (6, n)."""
        return -ca.mtimes(se3.gamma2(se3.inverse(self.forward(theta))), self.jacobian(theta))
