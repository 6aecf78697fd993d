"""What a task asks of the object: the goal types of a task file and the path each one means.

Every goal answers the same three questions through its ``path`` (``models.motion.ObjectPath``):
the object's body twist now (``path.body_twist(s) · path.speed(s)``), how much is left
(``path.length - s``) and whether it is reached (the object at ``path.T_end``). The search
follows the path; it does not assume an angle.

* ``RotateGoal``: turn by an angle about a palm axis through a point (default the object-frame
  origin at the start), at a rate;
* ``OrientGoal``: reach an orientation along the geodesic, turning about the object origin
  (which stays where it is);
* ``PoseGoal``: reach a pose, the origin on the straight line and the orientation on the
  geodesic (``models.motion.StraightPiece``), at a linear and an angular rate;
* ``WaypointsGoal``: pass poses in order, each reached as a ``PoseGoal``.

Conventions: palm frame, SI units, radians; ``T_PO`` the pose of the object in the palm.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hyperjump.models import se3
from hyperjump.models.motion import ObjectPath, rotation_piece, straight_piece


@dataclass(frozen=True, eq=False)
class RotateGoal:
    """Turn the object by ``angle`` (rad, right-hand rule) about the unit ``axis`` (palm frame)
    through the palm point ``centre`` (m; None: the object-frame origin at the start), at
    angular speed ``rate`` (rad/s)."""

    axis: np.ndarray
    angle: float
    rate: float
    centre: np.ndarray | None = None

    kind = "rotate"

    @property
    def angular_velocity(self) -> np.ndarray:
        """ω in the palm frame (rad/s), shape (3,): rate · sign(angle) · axis."""
        return self.rate * np.sign(self.angle) * self.axis

    @property
    def duration(self) -> float:
        """|angle| / rate (s)."""
        return abs(self.angle) / self.rate

    def centre_from(self, T_PO: np.ndarray) -> np.ndarray:
        """The palm point the axis passes through (m), (3,)."""
        return np.asarray(T_PO, dtype=float)[:3, 3] if self.centre is None else self.centre

    def path(self, T_PO: np.ndarray, length_scale: float) -> ObjectPath:
        """One screw piece about the axis; progress is the angle turned (rad)."""
        T_PO = np.asarray(T_PO, dtype=float)
        centre = self.centre_from(T_PO)
        return ObjectPath([rotation_piece(T_PO, self.axis, self.angle, self.rate, centre)])

    def target_pose(self, T_PO: np.ndarray) -> np.ndarray:
        """T_PO at the goal from T_PO at the start, (4, 4)."""
        T_PO = np.asarray(T_PO, dtype=float)
        c = self.centre_from(T_PO)
        R = np.asarray(se3.rotation_about(self.axis, self.angle))
        T = T_PO.copy()
        T[:3, :3] = R @ T_PO[:3, :3]
        T[:3, 3] = c + R @ (T_PO[:3, 3] - c)
        return T


@dataclass(frozen=True, eq=False)
class OrientGoal:
    """Bring the object to the orientation ``R_PO`` (3, 3) along the geodesic, turning about
    its origin at ``rate`` (rad/s)."""

    R_PO: np.ndarray
    rate: float

    kind = "orient"

    def target_pose(self, T_PO: np.ndarray) -> np.ndarray:
        """The start pose with the goal orientation, (4, 4)."""
        T = np.array(T_PO, dtype=float)
        T[:3, :3] = self.R_PO
        return T

    def path(self, T_PO: np.ndarray, length_scale: float) -> ObjectPath:
        """One straight piece without translation (the geodesic); progress in rad."""
        return _pieces(
            np.asarray(T_PO, dtype=float), [self.target_pose(T_PO)], length_scale, None, self.rate
        )


@dataclass(frozen=True, eq=False)
class PoseGoal:
    """Bring the object to the pose ``T_PO`` (4, 4): the origin on the straight line at most at
    ``linear_rate`` (m/s), the orientation on the geodesic at most at ``angular_rate`` (rad/s)
    (either may be None when the goal does not need it)."""

    T_PO: np.ndarray
    linear_rate: float | None = None
    angular_rate: float | None = None

    kind = "pose"

    def target_pose(self, T_PO: np.ndarray) -> np.ndarray:
        """The goal pose, (4, 4)."""
        return np.array(self.T_PO)

    def path(self, T_PO: np.ndarray, length_scale: float) -> ObjectPath:
        """One straight piece; progress in radian-equivalents (``models.motion``)."""
        return _pieces(
            np.asarray(T_PO, dtype=float),
            [self.T_PO],
            length_scale,
            self.linear_rate,
            self.angular_rate,
        )


@dataclass(frozen=True, eq=False)
class WaypointsGoal:
    """Pass the poses ``T_PO`` (k, 4, 4) in order, each reached as a ``PoseGoal`` with the
    rates given (m/s, rad/s)."""

    poses: tuple[np.ndarray, ...]
    linear_rate: float | None = None
    angular_rate: float | None = None

    kind = "waypoints"

    def target_pose(self, T_PO: np.ndarray) -> np.ndarray:
        """The last waypoint, (4, 4)."""
        return np.array(self.poses[-1])

    def path(self, T_PO: np.ndarray, length_scale: float) -> ObjectPath:
        """A straight piece to each waypoint in turn (a waypoint equal to the pose before it
        adds none)."""
        return _pieces(
            np.asarray(T_PO, dtype=float),
            self.poses,
            length_scale,
            self.linear_rate,
            self.angular_rate,
        )


def _pieces(
    T_start: np.ndarray,
    targets: Sequence[np.ndarray],
    length_scale: float,
    linear_rate: float | None,
    angular_rate: float | None,
) -> ObjectPath:
    pieces, T = [], T_start
    for target in targets:
        piece = straight_piece(T, target, length_scale, linear_rate, angular_rate)
        if piece is not None:
            pieces.append(piece)
            T = piece.T_end
    if not pieces:
        raise ValueError("the goal is the start pose: there is nothing to do")
    return ObjectPath(pieces)


Goal = RotateGoal | OrientGoal | PoseGoal | WaypointsGoal
