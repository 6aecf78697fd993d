"""Contact kinematics (paper §2.3): the contact chain (Theorem 1) and J~ (Theorem 2).

Body 1 of the paper's contact formulas is the **object**, body 2 the **fingertip**, and the
contact coordinates are ``phi = [u_o (2), u_f (2), psi]`` (correction B). Then

* ``T_FO = T_f(u_f) · T_psi(psi) · T_o(u_o)^{-1}`` (eq. 19) is the transformation from the
  fingertip body frame to the object body frame (the pose of the object in the fingertip);
* ``v = γ1(T_FO^{-1} dT_FO/dt) = J φ̇`` (eq. 29) is the object's velocity relative to the
  fingertip in the object body frame, and ``ṽ = γ2(T_o) v = J~ φ̇`` (eqs. 25, 27) the same
  velocity written in the object's contact frame C_co (the Gauss frame at u_o).
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from hyperjump.models import se3
from hyperjump.models.pose_solve import solve_pose
from hyperjump.models.surface import ParametricSurface
from hyperjump.models.symbolic import as_column, numeric_or_symbolic

#: R0 of eq. 26.
R0 = ca.DM([[0, 1], [-1, 0]])


@numeric_or_symbolic
def T_psi(psi: Any) -> Any:
    """T_ψ of eq. 17: the contact "joint" from C_cf to C_co (z flipped, rotation by ψ), (4, 4)."""
    c, s = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(
        ca.horzcat(c, -s, 0, 0),
        ca.horzcat(-s, -c, 0, 0),
        ca.horzcat(0, 0, -1, 0),
        ca.horzcat(0, 0, 0, 1),
    )


@numeric_or_symbolic
def R_psi(psi: Any) -> Any:
    """R_ψ of eq. 26, shape (2, 2)."""
    c, s = ca.cos(psi), ca.sin(psi)
    return ca.vertcat(ca.horzcat(c, -s), ca.horzcat(-s, -c))


def _split(phi: Any) -> tuple[Any, Any, Any]:
    phi = as_column(phi, 5, "phi")
    return phi[0:2], phi[2:4], phi[4]


@numeric_or_symbolic
def contact_kinematics(
    object_surface: ParametricSurface, finger_surface: ParametricSurface, phi: Any
) -> tuple[Any, Any, Any]:
    """The contact chain and its Jacobian in one evaluation of the two surfaces.

    Parameters
    ----------
    object_surface, finger_surface
        Surfaces in the object and fingertip body frames.
    phi : shape (5,)
        Contact coordinates [u_o; u_f; ψ].

    Returns
    -------
    T_FO : (4, 4)
        Fingertip body frame -> object body frame (Theorem 1, eq. 19).
    T_co : (4, 4)
        Object body frame -> object contact frame C_co (the Gauss frame T_1 at u_o).
    J_tilde : (6, 5)
        J~ of Theorem 2 (eq. 28).

    Symbolic for symbolic phi, numpy for numeric phi.
    """
    u_o, u_f, psi = _split(phi)
    _, T1, K1, Q1, M1 = object_surface.geometry(u_o)
    _, T2, K2, Q2, M2 = finger_surface.geometry(u_f)
    Rp = R_psi(psi)
    T_FO = ca.mtimes([T2, T_psi(psi), se3.inverse(T1)])
    zeros_2 = ca.DM.zeros(2, 1)
    J_tilde = ca.vertcat(
        ca.horzcat(-M1, ca.mtimes(Rp, M2), zeros_2),
        ca.DM.zeros(1, 5),
        ca.horzcat(ca.mtimes([R0, K1, M1]), ca.mtimes([R0, Rp, K2, M2]), zeros_2),
        ca.horzcat(-ca.mtimes(Q1, M1), -ca.mtimes(Q2, M2), 1),
    )
    return T_FO, T1, J_tilde


@numeric_or_symbolic
def contact_transform(
    object_surface: ParametricSurface, finger_surface: ParametricSurface, phi: Any
) -> Any:
    """T_FO = T_f(u_f) T_ψ T_o(u_o)^{-1} (Theorem 1, eq. 19): fingertip -> object, (4, 4)."""
    return contact_kinematics(object_surface, finger_surface, phi)[0]


@numeric_or_symbolic
def contact_jacobian(
    object_surface: ParametricSurface, finger_surface: ParametricSurface, phi: Any
) -> Any:
    """J~ of Theorem 2 (eq. 28): ṽ = J~ φ̇, shape (6, 5). Rows [v_x, v_y, v_z, ω_x, ω_y, ω_z].

    ::

        J~ = [[ -M_o,          R_ψ M_f,           0 ],
              [  0,            0,                 0 ],
              [  R0 K_o M_o,   R0 R_ψ K_f M_f,    0 ],
              [ -Q_o M_o,     -Q_f M_f,           1 ]]
    """
    return contact_kinematics(object_surface, finger_surface, phi)[2]


@numeric_or_symbolic
def contact_body_jacobian(
    object_surface: ParametricSurface, finger_surface: ParametricSurface, phi: Any
) -> Any:
    """J = γ2(T_o^{-1}) J~ (eq. 29): γ1(T_FO^{-1} dT_FO/dt) = J φ̇, shape (6, 5)."""
    _, T_co, J_tilde = contact_kinematics(object_surface, finger_surface, phi)
    return ca.mtimes(se3.gamma2(se3.inverse(T_co)), J_tilde)


#: Rows of J~ that are not identically zero (all but v_z): the contact equations invert them.
_NONZERO_ROWS = [0, 1, 3, 4, 5]


@numeric_or_symbolic
def contact_equations(
    object_surface: ParametricSurface,
    finger_surface: ParametricSurface,
    phi: Any,
    v_tilde: Any,
) -> Any:
    """φ̇ from a contact velocity: J~ of eq. 28 inverted (the contact equations of [15]).

    Parameters
    ----------
    phi : shape (5,)
        Contact coordinates [u_o; u_f; ψ].
    v_tilde : shape (6,)
        Contact velocity [v_x, v_y, v_z, ω_x, ω_y, ω_z] in C_co. Its v_z must be zero (a
        motion that keeps contact); it is not used.

    Returns
    -------
    shape (5,)
        φ̇ with J~ φ̇ = ṽ. J~ restricted to its five non-zero rows is invertible when the
        relative curvature K_o + R_ψ K_f R_ψ is; otherwise the result is not finite.
    """
    v_tilde = as_column(v_tilde, 6, "v_tilde")
    J_tilde = contact_kinematics(object_surface, finger_surface, phi)[2]
    return ca.solve(J_tilde[_NONZERO_ROWS, :], v_tilde[_NONZERO_ROWS])


def solve_contact_coordinates(
    object_surface: ParametricSurface,
    finger_surface: ParametricSurface,
    T_FO: Any,
    phi0: Any,
) -> tuple[np.ndarray, float]:
    """The contact coordinates φ with ``contact_transform(φ) = T_FO`` (Gauss-Newton on eq. 29,
    ``models.pose_solve``).

    Parameters
    ----------
    T_FO : shape (4, 4)
        The wanted pose of the object in the fingertip frame.
    phi0 : shape (5,)
        Starting guess [u_o; u_f; ψ].

    Returns
    -------
    phi : numpy.ndarray, shape (5,)
        The best φ found, also when the surfaces do not touch at T_FO.
    error : float
        Its remaining pose error (m or rad); the caller decides whether that is close enough
        (``POSE_SOLVE_ACCEPT``), as for ``Chain.inverse_kinematics``.
    """
    return solve_pose(
        lambda p: contact_transform(object_surface, finger_surface, p),
        lambda p: contact_body_jacobian(object_surface, finger_surface, p),
        T_FO,
        np.asarray(phi0, dtype=float).reshape(5),
    )


#: Points per coordinate of the grid that ``contact_guess`` searches (count), and the weight
#: of the normal mismatch against the point distance, as a fraction of the surfaces' size.
GUESS_GRID = 24
GUESS_NORMAL_WEIGHT = 0.1


def contact_guess(
    object_surface: ParametricSurface,
    object_patch: Any,
    finger_surface: ParametricSurface,
    finger_patch: Any,
    T_FO: Any,
) -> np.ndarray:
    """A starting φ for ``solve_contact_coordinates`` at a pose T_FO (4, 4): the pair of grid
    points of the two patches (object, fingertip) closest in position with opposite normals,
    and the ψ that best aligns their frames (eq. 17). Patches are ((u0, u1), (v0, v1)),
    clipped to the surfaces' boxes. Returns shape (5,)."""
    T_FO = np.asarray(T_FO, dtype=float)
    uo, frames_o = object_surface.patch_grid(object_patch, GUESS_GRID)
    uf, frames_f = finger_surface.patch_grid(finger_patch, GUESS_GRID)
    in_tip = T_FO[None] @ frames_o
    p_o, n_o = in_tip[:, :3, 3], in_tip[:, :3, 2]
    p_f, n_f = frames_f[:, :3, 3], frames_f[:, :3, 2]
    size = max(np.ptp(np.vstack([p_o, p_f]), axis=0).max(), np.finfo(float).tiny)
    w = GUESS_NORMAL_WEIGHT * size
    # the pair with the least |p_o - p_f|² + w² |n_o + n_f|²: the nearest neighbours of the
    # points [p_o, w n_o] among [p_f, -w n_f] (6-D)
    from scipy.spatial import cKDTree

    cost, nearest = cKDTree(np.hstack([p_f, -w * n_f])).query(np.hstack([p_o, w * n_o]))
    a = int(np.argmin(cost))
    b = int(nearest[a])
    R = (se3.inverse(frames_f[b]) @ in_tip[a])[:3, :3]  # [[c, -s, 0], [-s, -c, 0], [0, 0, -1]]
    psi = float(np.arctan2(-(R[0, 1] + R[1, 0]), R[0, 0] - R[1, 1]))
    return np.r_[uo[a], uf[b], psi]
