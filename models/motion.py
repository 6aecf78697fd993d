"""Paths of the object: curves T_PO(s) in SE(3) parametrised by a progress variable s.

A goal (turn by an angle, reach an orientation or a pose, pass waypoints) is a path of the
object from its start pose, made of pieces; velocity control follows it (paper §3.3.3,
eqs. 49-50: the body twist of the object is what each finger must produce). Each piece gives
its pose, its body twist per unit of progress ``dT/ds`` (so that the object's body velocity is
``V = body_twist(s) · ds/dt``) and its nominal speed ``ds/dt``.

Progress is measured in radian-equivalents: a piece's length is its rotation angle (rad)
plus its translation divided by a length scale L (m): ``S = θ + |Δp| / L``. A rotation goal
thus has its angle as its length, and "samples per radian" or "half a turn of look-ahead"
mean the same for every goal.

Two kinds of piece:

* ``ScrewPiece``: a constant body twist, ``T(s) = T_0 exp(s V)``: a rotation about a fixed
  axis through any point (``rotation_twist``), or any screw motion;
* ``StraightPiece``: the object origin moves on the straight line from p_0 to p_1 while the
  orientation turns along the geodesic from R_0 to R_1, both uniformly in s:
  ``p(s) = p_0 + (s/S) Δp``, ``R(s) = R_0 Rot(a, (s/S) θ)`` with ``R_0^T R_1 = Rot(a, θ)``.
  This is the motion OMPL's SE(3) space interpolates (a straight line in R³ and a slerp in
  SO(3)), so an object path planned by OMPL is followed exactly as it was checked; and the
  object's centre goes straight to the target, which a screw motion (a helix about its axis)
  would not.

Conventions: ``T_ab`` is the pose of frame b in frame a; twists are [v; ω]; the body twist of
T(s) is ``γ1(T^{-1} dT/ds)`` (object frame). SI units, radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from hyperjump.models import se3
from hyperjump.models.tolerances import PATH_JOIN_TOL
from hyperjump.models.validation import check_transform, check_unit_vector


def rotation_twist(
    T_PO: np.ndarray, axis: np.ndarray, rate: float, centre: np.ndarray | None = None
) -> np.ndarray:
    """The constant body twist of a rotation at ``rate`` (rad/s) about a palm-fixed axis.

    Parameters
    ----------
    T_PO : (4, 4)
        The object's pose at the start (any pose along the motion gives the same twist).
    axis : (3,)
        Unit axis in the palm frame; positive rate turns right-handedly about it.
    rate
        Angular speed (rad/s), or rad per unit of progress.
    centre : (3,), optional
        A palm point on the axis (m); default the palm origin.

    Returns
    -------
    (6,)
        ``γ2(T_PO) [-ω × c; ω]``, ω = rate axis: the spatial twist about the axis written as
        the body twist γ1(T_PO^{-1} dT_PO/dt).
    """
    axis = check_unit_vector(axis, "axis")
    c = np.zeros(3) if centre is None else _finite(centre, (3,), "centre")
    w = rate * axis
    return np.asarray(se3.gamma2(T_PO)) @ np.r_[-np.cross(w, c), w]


def _finite(value, shape: tuple[int, ...], name: str) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: expected finite numbers, got {array.tolist()}")
    return array


def axis_angle(R: np.ndarray) -> tuple[np.ndarray, float]:
    """Unit axis (3,) and angle θ in [0, π] of a rotation matrix, from its quaternion (exact
    at a half turn, where the matrix logarithm loses the axis); the axis is (0, 0, 1) for the
    identity."""
    w, *v = se3.quaternion_from_rotation(np.asarray(R, dtype=float))
    v = np.asarray(v)
    s = float(np.linalg.norm(v))
    if s == 0.0:
        return np.array([0.0, 0.0, 1.0]), 0.0
    return v / s, 2.0 * math.atan2(s, w)


@dataclass(frozen=True, eq=False)
class ScrewPiece:
    """A piece with a constant body twist: ``T(s) = T_start exp(s · twist)``, s in [0, length].

    Attributes
    ----------
    T_start : (4, 4)
        The pose at s = 0.
    twist : (6,)
        Body twist per unit of progress (m and rad per radian-equivalent).
    length
        Progress at the end (radian-equivalents), > 0.
    speed
        Nominal ds/dt (radian-equivalents per second), > 0.
    """

    T_start: np.ndarray
    twist: np.ndarray
    length: float
    speed: float
    T_end: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "T_start", check_transform(self.T_start, "T_start"))
        object.__setattr__(self, "twist", _finite(self.twist, (6,), "twist"))
        _check_positive(self.length, "length")
        _check_positive(self.speed, "speed")
        object.__setattr__(self, "T_end", self.pose(self.length))

    def pose(self, s: float) -> np.ndarray:
        """T(s), (4, 4)."""
        return self.T_start @ np.asarray(se3.exp(s * self.twist))

    def body_twist(self, s: float) -> np.ndarray:
        """dT/ds as a body twist, (6,): the same at every s."""
        return self.twist


@dataclass(frozen=True, eq=False)
class StraightPiece:
    """A straight line of the origin with the geodesic of the orientation (module docstring).

    Attributes
    ----------
    T_start, T_end : (4, 4)
        The poses at s = 0 and s = length.
    length
        θ + |Δp| / L (radian-equivalents), > 0.
    speed
        Nominal ds/dt, > 0.
    """

    T_start: np.ndarray
    T_end: np.ndarray
    length: float
    speed: float
    axis: np.ndarray = field(init=False)  # body frame, unit
    angle: float = field(init=False)  # rad, in [0, π]

    def __post_init__(self) -> None:
        object.__setattr__(self, "T_start", check_transform(self.T_start, "T_start"))
        object.__setattr__(self, "T_end", check_transform(self.T_end, "T_end"))
        _check_positive(self.length, "length")
        _check_positive(self.speed, "speed")
        axis, angle = axis_angle(self.T_start[:3, :3].T @ self.T_end[:3, :3])
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "angle", angle)

    @property
    def displacement(self) -> np.ndarray:
        """p_end - p_start in the palm frame (m), (3,)."""
        return self.T_end[:3, 3] - self.T_start[:3, 3]

    def _rotation(self, s: float) -> np.ndarray:
        turn = np.asarray(se3.rotation_about(self.axis, self.angle * s / self.length))
        return self.T_start[:3, :3] @ turn

    def pose(self, s: float) -> np.ndarray:
        """T(s), (4, 4); exactly ``T_end`` at s = length."""
        if s == self.length:
            return self.T_end.copy()
        T = np.eye(4)
        T[:3, :3] = self._rotation(s)
        T[:3, 3] = self.T_start[:3, 3] + (s / self.length) * self.displacement
        return T

    def body_twist(self, s: float) -> np.ndarray:
        """dT/ds as a body twist, (6,): [R(s)^T Δp / S; a θ / S]."""
        v = self._rotation(s).T @ self.displacement / self.length
        return np.r_[v, self.axis * (self.angle / self.length)]


PathPiece = ScrewPiece | StraightPiece


def _check_positive(value: float, name: str) -> None:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name}: expected a positive finite number, got {value!r}")


def straight_length(T_start: np.ndarray, T_end: np.ndarray, length_scale: float) -> float:
    """The progress length of the straight piece between two poses: θ + |Δp| / L."""
    distance = float(np.linalg.norm(np.asarray(T_end)[:3, 3] - np.asarray(T_start)[:3, 3]))
    _, angle = axis_angle(np.asarray(T_start)[:3, :3].T @ np.asarray(T_end)[:3, :3])
    return angle + distance / length_scale


def straight_piece(
    T_start: np.ndarray,
    T_end: np.ndarray,
    length_scale: float,
    linear_rate: float | None,
    angular_rate: float | None,
) -> StraightPiece | None:
    """The straight piece from T_start to T_end, or None when they are the same pose.

    Its nominal speed keeps the origin's speed at most ``linear_rate`` (m/s) and the angular
    speed at most ``angular_rate`` (rad/s), one of them reached.

    Raises
    ------
    ValueError
        When the piece translates without ``linear_rate`` or turns without ``angular_rate``.
    """
    T_start = check_transform(T_start, "T_start")
    T_end = check_transform(T_end, "T_end")
    _check_positive(length_scale, "length_scale")
    distance = float(np.linalg.norm(T_end[:3, 3] - T_start[:3, 3]))
    _, angle = axis_angle(T_start[:3, :3].T @ T_end[:3, :3])
    length = angle + distance / length_scale
    if length == 0.0:
        return None
    speeds = []
    if distance > 0:
        if linear_rate is None:
            raise ValueError(
                f"the motion translates the object by {distance:.6g} m: expected linear_rate (m/s)"
            )
        speeds.append(linear_rate * length / distance)
    if angle > 0:
        if angular_rate is None:
            raise ValueError(
                f"the motion turns the object by {angle:.6g} rad: expected angular_rate (rad/s)"
            )
        speeds.append(angular_rate * length / angle)
    return StraightPiece(T_start, T_end, length, min(speeds))


def rotation_piece(
    T_start: np.ndarray,
    axis: np.ndarray,
    angle: float,
    rate: float,
    centre: np.ndarray,
) -> ScrewPiece:
    """Turn by ``angle`` (rad, signed, right-hand rule) about the palm ``axis`` through the
    palm point ``centre`` (m), at ``rate`` (rad/s). Progress is the angle turned (rad)."""
    if not (math.isfinite(angle) and angle != 0):
        raise ValueError(f"angle: expected a non-zero finite angle (rad), got {angle!r}")
    twist = rotation_twist(T_start, axis, math.copysign(1.0, angle), centre)
    return ScrewPiece(T_start, twist, abs(angle), rate)


class ObjectPath:
    """Pieces joined end to end; the global progress s runs over [0, length].

    Parameters
    ----------
    pieces
        At least one; each starts where the previous one ends (within ``PATH_JOIN_TOL``).
    """

    def __init__(self, pieces: Sequence[PathPiece]) -> None:
        self.pieces: tuple[PathPiece, ...] = tuple(pieces)
        if not self.pieces:
            raise ValueError("pieces: expected at least one piece")
        for k in range(1, len(self.pieces)):
            gap = np.abs(self.pieces[k - 1].T_end - self.pieces[k].T_start).max()
            if gap > PATH_JOIN_TOL:
                raise ValueError(
                    f"pieces[{k}]: starts {gap:.3g} away from where piece {k - 1} ends"
                )
        lengths = [p.length for p in self.pieces]
        #: Progress at the start of each piece and at the end, (n + 1,).
        self.boundaries = np.r_[0.0, np.cumsum(lengths)]

    @property
    def length(self) -> float:
        """Total progress (radian-equivalents)."""
        return float(self.boundaries[-1])

    @property
    def T_start(self) -> np.ndarray:
        """The pose at s = 0, (4, 4)."""
        return self.pieces[0].T_start

    @property
    def T_end(self) -> np.ndarray:
        """The pose at the end (the goal), (4, 4)."""
        return self.pieces[-1].T_end

    def index(self, s: float) -> int:
        """The piece that s lies in (at a boundary: the one that starts there, but the last)."""
        k = int(np.searchsorted(self.boundaries, s, side="right")) - 1
        return min(max(k, 0), len(self.pieces) - 1)

    def piece_end(self, s: float) -> float:
        """Progress at the end of the piece that s lies in."""
        return float(self.boundaries[self.index(s) + 1])

    def _local(self, s: float) -> tuple[PathPiece, float]:
        k = self.index(s)
        return self.pieces[k], min(max(s - float(self.boundaries[k]), 0.0), self.pieces[k].length)

    def pose(self, s: float) -> np.ndarray:
        """T_PO(s), (4, 4)."""
        piece, local = self._local(s)
        return piece.pose(local)

    def body_twist(self, s: float) -> np.ndarray:
        """dT/ds as a body twist at s, (6,)."""
        piece, local = self._local(s)
        return piece.body_twist(local)

    def speed(self, s: float) -> float:
        """Nominal ds/dt at s (radian-equivalents per second)."""
        return self._local(s)[0].speed


def pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """How far apart two poses are: (|p_b - p_a| (m), rotation angle of R_a^T R_b (rad))."""
    T_a, T_b = np.asarray(T_a, dtype=float), np.asarray(T_b, dtype=float)
    distance = float(np.linalg.norm(T_b[:3, 3] - T_a[:3, 3]))
    return distance, se3.rotation_angle(T_a[:3, :3].T @ T_b[:3, :3])
