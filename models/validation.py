"""Validators for numeric input (one per kind of value) and the numerical rank.

Each validator returns the value as a float array and raises ``ValueError`` saying what was
expected and what came, e.g. ``T_BS: expected shape (4, 4), got (3, 4)``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hyperjump.models.tolerances import RANK_RTOL, ROTATION_TOL


def check_transform(T: Any, name: str) -> np.ndarray:
    """Validate a numeric rigid transformation.

    Returns
    -------
    numpy.ndarray, shape (4, 4)

    Raises
    ------
    ValueError
        If the shape is not (4, 4), an entry is not finite, the last row is not [0, 0, 0, 1]
        or the rotation block is not a rotation (within ``ROTATION_TOL``).
    """
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ValueError(f"{name}: expected shape (4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError(f"{name}: expected finite numbers, got {T.tolist()}")
    if np.abs(T[3] - [0, 0, 0, 1]).max() > 0:
        raise ValueError(f"{name}: expected last row [0, 0, 0, 1], got {T[3].tolist()}")
    R = T[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > ROTATION_TOL or np.linalg.det(R) < 0:
        raise ValueError(f"{name}: expected a rotation matrix (R^T R = I, det R = +1)")
    return T


def check_unit_vector(a: Any, name: str) -> np.ndarray:
    """Validate a unit 3-vector (within ``ROTATION_TOL``); returns shape (3,)."""
    a = np.asarray(a, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"{name}: expected shape (3,), got {a.shape}")
    if not np.all(np.isfinite(a)) or abs(np.linalg.norm(a) - 1) > ROTATION_TOL:
        raise ValueError(f"{name}: expected a unit vector, got {a.tolist()}")
    return a


def numerical_rank(A: np.ndarray) -> int:
    """Rank of A: singular values above ``RANK_RTOL`` times the largest one."""
    if A.size == 0:
        return 0
    s = np.linalg.svd(A, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * max(s[0], np.finfo(float).tiny)))
