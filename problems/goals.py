"""What a task asks of the object: the goal types of a task file and the path each one means.

Every goal answers the same three questions through its ``path`` (``models.motion.ObjectPath``):
the object's body twist now (``path.body_twist(s) · path.speed(s)``), how much is left
(``path.length - s``) and whether it is reached (the object at ``path.T_end``). The search
follows the path; it does not assume an angle. What else it asks of a goal (whether the motion
could go on past its end, the progress as an angle and in words) is the ``Goal`` protocol: a
new kind of goal is a class with these members, and the search plans it as it is.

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

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from hyperjump.models import se3
from hyperjump.models.motion import ObjectPath, rotation_piece, straight_piece


class Goal(Protocol):
    """What the planners ask of a goal.

    Attributes
    ----------
    kind
        Its name in reports ("rotate", "pose", …).
    periodic
        The motion could go on past the goal as it went so far (a turn): the search then
        leaves the hand ready to continue and plans its jumps as if the motion went on.
    """

    kind: str
    periodic: bool

    def path(self, T_PO: np.ndarray, length_scale: float) -> ObjectPath:
        """The object's path from the pose T_PO (4, 4) at the start; ``length_scale`` (m)
        turns translation into progress (radian-equivalents, ``models.motion``)."""
        ...

    def object_angle(self, progress: float) -> float:
        """The object's rotation about the goal's axis (rad, signed) after ``progress``
        along its path; 0 for a goal without an axis."""
        ...

    def how_far(self, progress: float, length: float) -> str:
        """How far the object got (``progress`` of the path's ``length``), in words."""
        ...


class _AlongThePath:
    """``Goal``'s members for a goal without an axis that ends where its path does."""

    periodic = False

    def object_angle(self, progress: float) -> float:
        """0: the goal has no axis."""
        return 0.0

    def how_far(self, progress: float, length: float) -> str:
        """The progress along the path, in words."""
        return f"the object made {progress:.6g} of {length:.6g} of its path"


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
    periodic = True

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

    def object_angle(self, progress: float) -> float:
        """The angle turned (rad), signed as ``angle``: progress is the angle's size."""
        return math.copysign(progress, self.angle)

    def how_far(self, progress: float, length: float) -> str:
        """The angle turned, in words."""
        return f"the object turned by {progress:.6g} rad"


@dataclass(frozen=True, eq=False)
class OrientGoal(_AlongThePath):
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
class PoseGoal(_AlongThePath):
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
class WaypointsGoal(_AlongThePath):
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
