"""Gauss-Newton on a pose: find x with forward(x) = T_target, for chains and contact chains.

One solver serves the inverse kinematics of a finger (``Chain.forward`` with the Jacobian of
eq. 9) and the contact coordinates of a touching pair (``contact_transform`` with J of
eq. 29): both give the body Jacobian of the pose they map to, so the step solves
``J Δx = log(forward(x)^{-1} T_target)`` in the least-squares, minimum-norm sense, with
backtracking when a full step does not reduce the error.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hyperjump.models import se3
from hyperjump.models.tolerances import POSE_SOLVE_ITERATIONS, POSE_SOLVE_MIN_STEP, POSE_SOLVE_TOL


def solve_pose(
    forward: Callable[[np.ndarray], np.ndarray],
    body_jacobian: Callable[[np.ndarray], np.ndarray],
    T_target: np.ndarray,
    x0: np.ndarray,
) -> tuple[np.ndarray, float]:
    """The best x with forward(x) = T_target, and its remaining error.

    Parameters
    ----------
    forward
        x (n,) -> pose (4, 4).
    body_jacobian
        x -> J (6, n) with γ1(T^{-1} dT/dt) = J ẋ.
    T_target : shape (4, 4)
    x0 : shape (n,)
        Starting point.

    Returns
    -------
    x : numpy.ndarray, shape (n,)
        The best point found.
    error : float
        Largest entry of log(forward(x)^{-1} T_target) (m or rad); at most
        ``POSE_SOLVE_TOL`` when the target was reached.
    """
    target = np.asarray(T_target, dtype=float)

    def residual(x: np.ndarray) -> np.ndarray:
        return np.asarray(se3.log(se3.inverse(forward(x)) @ target))

    x = np.array(x0, dtype=float)
    e = residual(x)
    for _ in range(POSE_SOLVE_ITERATIONS):
        if np.abs(e).max() < POSE_SOLVE_TOL:
            break
        step = np.linalg.lstsq(np.asarray(body_jacobian(x)), e, rcond=None)[0]
        fraction = 1.0
        while fraction >= POSE_SOLVE_MIN_STEP:
            x_new = x + fraction * step
            e_new = residual(x_new)
            if np.linalg.norm(e_new) < np.linalg.norm(e):
                break
            fraction /= 2
        else:
            break
        x, e = x_new, e_new
    return x, float(np.abs(e).max())
