"""The object's path around the task's obstacles: OMPL in SE(3), FCL for validity.

The goal's path (``problems.goals``) is a sequence of pieces; a piece whose motion would bring
the object, or the fingertips carried with it, closer to an obstacle than the margin is
replaced by a path that OMPL plans in SE(3) (RRTConnect, then shortened) between the
piece's ends. OMPL's SE(3) space interpolates a straight line in position and the geodesic in
orientation, which is what ``models.motion.StraightPiece`` follows: the path the search
follows is the one that was checked, edge by edge at the checking resolution.

What is checked: the object and the fingertips, placed as they are at the start of the piece
relative to the object (they roll a little as the object moves; the search's own solidity limit
catches the rest), against every obstacle, keeping ``clearance + margin``. The finger links are
not: where they reach depends on the grasp, which the path does not know.

Budgets are counts (validity checks), not seconds: the same seed gives the same path on any
machine.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable

import numpy as np
from ompl import base as ob

from hyperjump.models import se3
from hyperjump.models.geometry import CollisionScene
from hyperjump.models.motion import (
    ObjectPath,
    StraightPiece,
    axis_angle,
    pose_error,
    straight_length,
)
from hyperjump.planner.errors import Infeasible
from hyperjump.planner.search.manifold import rrt_connect
from hyperjump.problems import Problem

log = logging.getLogger(__name__)

#: The object keeps this much more than the scene's clearance from the obstacles, as a
#: fraction of the task's length scale: room for the contacts to roll (dimensionless).
MARGIN_FRACTION = 0.1
#: Checking resolution of a straight piece: a step of at most this fraction of the length
#: scale in translation or this angle in rotation (dimensionless, rad).
STEP_FRACTION = 0.02
STEP_ANGLE = 0.02
#: The search box around the piece's ends, grown by this many length scales each way.
BOX_SCALES = 3.0
#: Validity checks OMPL may make for one piece (count).
CHECK_BUDGET = 200_000


class _Carried:
    """The object and the fingertips, rigidly carried, against the obstacles."""

    def __init__(self, problem: Problem) -> None:
        self.scene = CollisionScene(clearance=0.0)
        self.offsets: dict[str, np.ndarray] = {}
        self.obstacles: list[str] = []
        q0 = np.asarray(problem.q0)
        poses = problem.body_poses(q0, np.asarray(problem.T_PO0))
        T_OP0 = se3.inverse(np.asarray(problem.T_PO0))
        for body in problem.bodies:
            if body.static:
                self.scene.add_body(body.name, body.shapes)
                self.obstacles.append(body.name)
            elif body.finger is None or body.link is None:  # the object, the fingertips
                self.scene.add_body(body.name, body.shapes)
                self.offsets[body.name] = T_OP0 @ poses[body.name]
        self.scene.set_poses({name: np.eye(4) for name in self.obstacles})
        self.margin = problem.clearance + MARGIN_FRACTION * problem.length_scale

    def clearance(self, T_PO: np.ndarray) -> float:
        """The smallest distance (m) of a carried body to an obstacle, the object at T_PO."""
        self.scene.set_poses({name: T_PO @ T for name, T in self.offsets.items()})
        return min(self.scene.distance(a, b).distance for a in self.offsets for b in self.obstacles)

    def clear(self, T_PO: np.ndarray) -> bool:
        return self.clearance(T_PO) >= self.margin


def _steps(piece, scale: float) -> int:
    """Checks along a piece: steps of at most ``STEP_FRACTION`` length scales of the origin's
    travel and ``STEP_ANGLE`` of rotation."""
    if isinstance(piece, StraightPiece):
        move, turn = float(np.linalg.norm(piece.displacement)), piece.angle
    else:  # a screw piece: bounds from its constant body twist
        move = float(np.linalg.norm(piece.twist[:3])) * piece.length
        turn = float(np.linalg.norm(piece.twist[3:])) * piece.length
    return max(int(np.ceil(max(move / (STEP_FRACTION * scale), turn / STEP_ANGLE))), 1)


def _piece_clear(carried: _Carried, piece, scale: float) -> bool:
    n = _steps(piece, scale)
    return all(carried.clear(piece.pose(piece.length * k / n)) for k in range(n + 1))


def around_obstacles(
    problem: Problem, path: ObjectPath, report: Callable[[str], None]
) -> ObjectPath:
    """``path``, with every piece that comes too close to an obstacle replaced by an OMPL
    path between its ends; the path itself when the task has no obstacles.

    Raises
    ------
    hyperjump.planner.errors.Infeasible
        When an end of a piece is itself too close to an obstacle, or OMPL finds no path
        within its budget.
    """
    if not any(b.static for b in problem.bodies):
        return path
    carried = _Carried(problem)
    scale = problem.length_scale
    pieces = []
    for k, piece in enumerate(path.pieces):
        if _piece_clear(carried, piece, scale):
            pieces.append(piece)
            continue
        for label, T in (("start", piece.T_start), ("end", piece.T_end)):
            if not carried.clear(T):
                raise Infeasible(
                    f"the object's path: the {label} of piece {k + 1} is within "
                    f"{carried.margin:.3g} m of an obstacle ({carried.clearance(T):.3g} m)"
                )
        poses = _plan_translation(carried, piece.T_start, piece.T_end, scale)
        if poses is None:  # no way round by translation alone: let the object turn too
            poses = _plan_se3(carried, piece.T_start, piece.T_end, scale)
        if poses is None:
            raise Infeasible(
                f"the object's path: no path of piece {k + 1} around the obstacles within "
                f"{CHECK_BUDGET} checks"
            )
        for T_a, T_b in itertools.pairwise(poses):
            length = straight_length(T_a, T_b, scale)
            if length > 0:  # at the progress speed of the piece it replaces
                pieces.append(StraightPiece(T_a, T_b, length, piece.speed))
        report(f"object path: piece {k + 1} goes around the obstacles in {len(poses) - 1} pieces")
    out = ObjectPath(pieces)
    distance, angle = pose_error(out.T_end, path.T_end)
    log.debug("object path ends %.3g m, %.3g rad from the goal", distance, angle)
    return out


def _geodesic(T_start: np.ndarray, T_end: np.ndarray):
    """R(σ), σ in [0, 1]: the orientation along the geodesic from T_start's to T_end's."""
    R0 = T_start[:3, :3]
    axis, angle = axis_angle(R0.T @ T_end[:3, :3])
    return lambda sigma: R0 @ np.asarray(se3.rotation_about(axis, angle * sigma))


def _plan_translation(
    carried: _Carried, T_start: np.ndarray, T_end: np.ndarray, scale: float
) -> list[np.ndarray] | None:
    """Poses from T_start to T_end around the obstacles by translation (OMPL in R³): the
    orientation at a position is the geodesic's at the position's projection onto the straight
    line, so that it turns as along the straight path (not at all for a translation), and
    linearly in σ along every straight edge, as ``StraightPiece`` interpolates it. None when
    OMPL finds no path within ``CHECK_BUDGET`` checks."""
    p0, p1 = T_start[:3, 3], T_end[:3, 3]
    d = p1 - p0
    dd = float(d @ d)
    rotation = _geodesic(T_start, T_end)

    def pose(x: np.ndarray) -> np.ndarray:
        sigma = float(np.clip((x - p0) @ d / dd, 0.0, 1.0)) if dd > 0 else 0.0
        T = np.eye(4)
        T[:3, :3] = rotation(sigma)
        T[:3, 3] = x
        return T

    space = ob.RealVectorStateSpace(3)
    space.setBounds(_bounds(T_start, T_end, scale))
    return _solve(
        space,
        lambda st: pose(np.array([st[0], st[1], st[2]])),
        lambda st, T: _set_point(st, T[:3, 3]),
        carried,
        T_start,
        T_end,
        scale,
    )


def _bounds(T_start: np.ndarray, T_end: np.ndarray, scale: float) -> ob.RealVectorBounds:
    bounds = ob.RealVectorBounds(3)
    low = np.minimum(T_start[:3, 3], T_end[:3, 3]) - BOX_SCALES * scale
    high = np.maximum(T_start[:3, 3], T_end[:3, 3]) + BOX_SCALES * scale
    for i in range(3):
        bounds.setLow(i, float(low[i]))
        bounds.setHigh(i, float(high[i]))
    return bounds


def _solve(
    space: ob.StateSpace,
    read: Callable[[ob.State], np.ndarray],
    place: Callable[[ob.State, np.ndarray], None],
    carried: _Carried,
    T_start: np.ndarray,
    T_end: np.ndarray,
    scale: float,
) -> list[np.ndarray] | None:
    """Poses (4, 4) from T_start to T_end, clear for ``carried``, by RRTConnect
    (``rrt_connect``: ``read`` makes a state a pose, ``place`` a pose a state) within
    ``CHECK_BUDGET`` validity checks, simplified, its ends exactly T_start and T_end; None
    when there is none."""
    checks = [0]

    def valid(T: np.ndarray) -> bool:
        checks[0] += 1
        return carried.clear(T)

    # checking resolution: a fraction of the space's extent, the step of a straight piece
    resolution = min(STEP_FRACTION * scale / space.getMaximumExtent(), 0.01)
    poses = rrt_connect(
        space,
        read,
        valid,
        place,
        T_start,
        T_end,
        lambda: checks[0] >= CHECK_BUDGET,
        resolution=resolution,
        simplify=True,
    )
    if poses is not None:
        poses[0], poses[-1] = T_start.copy(), T_end.copy()
    return poses


def _set_point(state, p: np.ndarray) -> None:
    for i in range(3):
        state[i] = float(p[i])


def _plan_se3(
    carried: _Carried, T_start: np.ndarray, T_end: np.ndarray, scale: float
) -> list[np.ndarray] | None:
    """Poses (4, 4) from T_start to T_end whose straight pieces are clear (OMPL in SE(3)), or
    None."""
    space = ob.SE3StateSpace()
    space.setBounds(_bounds(T_start, T_end, scale))
    return _solve(space, _pose, _set, carried, T_start, T_end, scale)


def _pose(state) -> np.ndarray:
    r = state.rotation()
    T = np.eye(4)
    T[:3, :3] = np.asarray(se3.quaternion_rotation([r.w, r.x, r.y, r.z]))
    T[:3, 3] = [state.getX(), state.getY(), state.getZ()]
    return T


def _set(state, T: np.ndarray) -> None:
    state.setXYZ(float(T[0, 3]), float(T[1, 3]), float(T[2, 3]))
    w, x, y, z = se3.quaternion_from_rotation(T[:3, :3])
    r = state.rotation()
    r.w, r.x, r.y, r.z = float(w), float(x), float(y), float(z)
