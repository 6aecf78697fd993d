"""Rigid motion (paper §2.1): the Hodge star, γ1, γ2, ad, inverse, exp and log.

Conventions (docs/design.md, pinned by ``tests/test_se3.py``):

* ``T_ab`` (4x4) is the transformation from frame a to frame b, i.e. the pose of b in a;
  ``T_ab @ T_bc = T_ac``.
* The body velocity of a motion T(t) is ``V = T^{-1} dT/dt`` (eq. 24), a 4x4 element of se(3).
* Twists are 6-vectors ``[v; ω]``: translational part first (γ1, eq. 3).

Every function accepts CasADi symbols or numbers (see ``models.symbolic``), but for the
conversions at the end (``quaternion_from_rotation``, ``rotation_angle``), which take numbers.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca
import numpy as np

from hyperjump.models.symbolic import as_column, as_matrix, numeric_or_symbolic


@numeric_or_symbolic
def hodge(w: Any) -> Any:
    """The Hodge star * : R^3 -> so(3) (§2.1; correction 1), ``hodge(w) @ x = w × x``.

    Parameters
    ----------
    w : array_like, shape (3,)

    Returns
    -------
    shape (3, 3), skew-symmetric.
    """
    w = as_column(w, 3, "w")
    return ca.vertcat(
        ca.horzcat(0, -w[2], w[1]),
        ca.horzcat(w[2], 0, -w[0]),
        ca.horzcat(-w[1], w[0], 0),
    )


@numeric_or_symbolic
def vee(W: Any) -> Any:
    """Inverse of the Hodge star: the 3-vector of a skew matrix (its skew part), shape (3,)."""
    W = as_matrix(W, (3, 3), "W")
    return 0.5 * ca.vertcat(W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1])


@numeric_or_symbolic
def transform(R: Any, d: Any) -> Any:
    """The 4x4 homogeneous transformation [[R, d], [0, 1]]."""
    R = as_matrix(R, (3, 3), "R")
    d = as_column(d, 3, "d")
    return ca.vertcat(ca.horzcat(R, d), ca.horzcat(0, 0, 0, 1))


def rotation(T: Any) -> Any:
    """The rotation block R of T = [[R, d], [0, 1]], shape (3, 3)."""
    return T[:3, :3]


def translation(T: Any) -> Any:
    """The translation d of T = [[R, d], [0, 1]]: (3, 1) for CasADi, (3,) for numpy."""
    return T[:3, 3]


@numeric_or_symbolic
def rotation_about(axis: Any, angle: Any) -> Any:
    """Rotation by ``angle`` (rad) about the unit ``axis`` (Rodrigues), shape (3, 3)."""
    a = as_column(axis, 3, "axis")
    W = hodge(a)
    return ca.DM.eye(3) + ca.sin(angle) * W + (1 - ca.cos(angle)) * ca.mtimes(W, W)


def _quaternion_matrix(w: Any, x: Any, y: Any, z: Any) -> tuple[tuple[Any, ...], ...]:
    """The rows of the rotation matrix of the unit quaternion (w, x, y, z): the one formula,
    for CasADi values (``quaternion_rotation``) and numpy arrays (``quaternion_rotations``)
    alike, so that both give the same doubles."""
    return (
        (1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


@numeric_or_symbolic
def quaternion_rotation(quaternion: Any) -> Any:
    """The rotation matrix of a unit quaternion (w, x, y, z) (files use this order), (3, 3)."""
    w, x, y, z = (as_column(quaternion, 4, "quaternion")[k] for k in range(4))
    return ca.vertcat(*(ca.horzcat(*row) for row in _quaternion_matrix(w, x, y, z)))


def quaternion_rotations(quaternions: np.ndarray) -> np.ndarray:
    """The rotation matrices (k, 3, 3) of unit quaternions (k, 4) (w first), numbers only:
    ``quaternion_rotation`` of every row at once, the same doubles."""
    Q = np.asarray(quaternions, dtype=float)
    if Q.ndim != 2 or Q.shape[1] != 4:
        raise ValueError(f"quaternions: expected shape (k, 4), got {Q.shape}")
    rows = _quaternion_matrix(Q[:, 0], Q[:, 1], Q[:, 2], Q[:, 3])
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


@numeric_or_symbolic
def inverse(T: Any) -> Any:
    """T^{-1} = [[R^T, -R^T d], [0, 1]] for T in SE(3), shape (4, 4)."""
    T = as_matrix(T, (4, 4), "T")
    Rt = T[:3, :3].T
    return ca.vertcat(ca.horzcat(Rt, -ca.mtimes(Rt, T[:3, 3])), ca.horzcat(0, 0, 0, 1))


@numeric_or_symbolic
def gamma1(V: Any) -> Any:
    """γ1 : se(3) -> R^6, V = [[Ω, v], [0, 0]] -> [v; ω] (eq. 3), shape (6,)."""
    V = as_matrix(V, (4, 4), "V")
    return ca.vertcat(V[:3, 3], vee(V[:3, :3]))


@numeric_or_symbolic
def twist_matrix(v: Any) -> Any:
    """Inverse of γ1: the 6-vector [v; ω] as the 4x4 matrix [[*ω, v], [0, 0]]."""
    v = as_column(v, 6, "twist")
    return ca.vertcat(ca.horzcat(hodge(v[3:]), v[:3]), ca.DM.zeros(1, 4))


@numeric_or_symbolic
def gamma2(T: Any) -> Any:
    """γ2 : SE(3) -> GL(6), [[R, d], [0, 1]] -> [[R^T, -R^T (*d)], [0, R^T]] (eq. 4).

    It satisfies γ2(T) γ1(V) = γ1(ad(T) V) (eq. 5) and γ2(A B) = γ2(B) γ2(A).
    Shape (6, 6).
    """
    T = as_matrix(T, (4, 4), "T")
    Rt = T[:3, :3].T
    return ca.vertcat(
        ca.horzcat(Rt, -ca.mtimes(Rt, hodge(T[:3, 3]))),
        ca.horzcat(ca.DM.zeros(3, 3), Rt),
    )


@numeric_or_symbolic
def ad(T: Any, V: Any) -> Any:
    """ad(T) : se(3) -> se(3), V -> T^{-1} V T (eq. 1): V rewritten in the frame T leads to."""
    T = as_matrix(T, (4, 4), "T")
    V = as_matrix(V, (4, 4), "V")
    return ca.mtimes([inverse(T), V, T])


#: Below this rotation angle (rad) exp and log use their Taylor series (exact to double
#: precision: the next term is below 1e-16 relative there).
_SMALL_ANGLE = 1e-4


@numeric_or_symbolic
def exp(v: Any) -> Any:
    """The exponential map R^6 -> SE(3) of a twist [v; ω] (unit time), shape (4, 4)."""
    v = as_column(v, 6, "twist")
    w = v[3:]
    theta2 = ca.dot(w, w)
    theta = ca.sqrt(theta2 + 1e-300)
    small = theta < _SMALL_ANGLE
    a = ca.if_else(small, 1 - theta2 / 6, ca.sin(theta) / theta)
    b = ca.if_else(small, 0.5 - theta2 / 24, (1 - ca.cos(theta)) / (theta2 + 1e-300))
    c = ca.if_else(
        small, 1.0 / 6 - theta2 / 120, (theta - ca.sin(theta)) / (theta2 * theta + 1e-300)
    )
    W = hodge(w)
    W2 = ca.mtimes(W, W)
    R = ca.DM.eye(3) + a * W + b * W2
    Vmat = ca.DM.eye(3) + b * W + c * W2
    return transform(R, ca.mtimes(Vmat, v[:3]))


@numeric_or_symbolic
def log(T: Any) -> Any:
    """The logarithm SE(3) -> R^6: the twist [v; ω] with exp(log(T)) = T, shape (6,).

    Defined for rotation angles in [0, π); used to report residuals of transformations
    (how far T_e1^{-1} T_ei is from the identity) in metres and radians.
    """
    T = as_matrix(T, (4, 4), "T")
    R = T[:3, :3]
    cos_theta = ca.fmin(ca.fmax((ca.trace(R) - 1) / 2, -1), 1)
    s = vee(R)  # sin(θ) · axis
    sin_theta = ca.norm_2(s)
    theta = ca.atan2(sin_theta, cos_theta)
    small = theta < _SMALL_ANGLE
    factor = ca.if_else(small, 1 + theta**2 / 6, theta / (sin_theta + 1e-300))
    w = factor * s
    W = hodge(w)
    theta2 = theta**2
    # V^{-1} = I - W/2 + (1/θ² - (1+cos θ)/(2 θ sin θ)) W²
    k = ca.if_else(
        small,
        1.0 / 12 + theta2 / 720,
        1 / (theta2 + 1e-300) - (1 + cos_theta) / (2 * theta * sin_theta + 1e-300),
    )
    V_inv = ca.DM.eye(3) - 0.5 * W + k * ca.mtimes(W, W)
    return ca.vertcat(ca.mtimes(V_inv, T[:3, 3]), w)


# ---------------------------------------------------------------- numbers only


def quaternion_from_rotation(R: np.ndarray) -> np.ndarray:
    """The unit quaternion (w, x, y, z) of a rotation matrix (3, 3): the inverse of
    ``quaternion_rotation``.

    Shepperd's method (the largest of w², x², y², z² is taken first, so no division by a
    small number). The sign is fixed: w > 0, or for a half turn (w = 0) the first non-zero
    of x, y, z positive. Shape (4,).
    """
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3):
        raise ValueError(f"R: expected shape (3, 3), got {R.shape}")
    trace = R[0, 0] + R[1, 1] + R[2, 2]
    k = int(np.argmax([trace, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        s = 2.0 * math.sqrt(max(1.0 + trace, 0.0))
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2.0 * math.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2.0 * math.sqrt(max(1.0 - R[0, 0] + R[1, 1] - R[2, 2], 0.0))
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * math.sqrt(max(1.0 - R[0, 0] - R[1, 1] + R[2, 2], 0.0))
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    q = np.array(q)
    q /= np.linalg.norm(q)
    first = next((x for x in q if x != 0.0), 1.0)
    return -q if first < 0 else q


def rotation_angle(R: np.ndarray) -> float:
    """The angle (rad, in [0, π]) of a rotation matrix (3, 3)."""
    R = np.asarray(R, dtype=float)
    cos = (np.trace(R) - 1.0) / 2.0
    sin = np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    return float(math.atan2(sin, cos))
