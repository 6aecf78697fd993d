"""Exact distances between the round collision shapes of a grasp, as one compiled function of
the configuration (paper §3.2, generalized joint limit (iv): solidity).

Spheres, capsules and capsule-modelled cylinders are the points within a radius of a segment
(a sphere's has length zero), so the signed distance of two of them is the distance of their
axis segments minus both radii: exact whether they are apart or overlap. The segments' end
points follow from the bodies' frames, which follow from the configuration by the chains'
forward kinematics (``Chain.frames``, eq. 6); the segment distance is Ericson's closed form
(``models.geometry.segment_segment_distance``) written in CasADi. So the distance of every
pair of round shapes at a configuration is one call of generated C (a few µs), where FCL and
Python took tens of µs a pair: it serves the solidity event of velocity control, every
sample's margin, re-engagement validity and the free finger's transit checks alike.

Shapes that are not round (boxes, meshes, FCL cylinders) are left to ``CollisionScene``.

A body is carried by the object (its pose T_PO, an input), by a frame of a finger (the frame
after joint k, or the fingertip frame), or by the palm (fixed). Conventions: palm frame, m.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from hyperjump.models.compiled import CompiledFunction, compile_function
from hyperjump.models.geometry import Capsule, Cylinder, Shape, Sphere
from hyperjump.models.system import GraspedSystem

#: Floor of a denominator in the segment distance (m²): parallel or degenerate segments take
#: the branch that does not divide by it.
_DENOMINATOR_FLOOR = 1e-300


@dataclass(frozen=True)
class Carrier:
    """What moves a body: ``"object"``, ``"palm"`` (fixed), or ``"finger"`` with the finger's
    index and the frame: the one after joint ``frame`` (0-based), or the fingertip frame when
    ``frame`` is None."""

    kind: str
    finger: int | None = None
    frame: int | None = None


def round_shape(shape: Shape) -> tuple[float, float] | None:
    """(radius, half length of the axis segment) of a round shape, else None."""
    if isinstance(shape, Sphere):
        return float(shape.radius), 0.0
    if isinstance(shape, Capsule) or (isinstance(shape, Cylinder) and shape.model == "capsule"):
        return float(shape.radius), 0.5 * float(shape.length)
    return None


def _clip01(x):
    return ca.fmin(ca.fmax(x, 0.0), 1.0)


def segment_distance(p0, p1, q0, q1, point_p: bool, point_q: bool):
    """Distance of the segments [p0, p1] and [q0, q1] (CasADi columns (3,)); ``point_p`` or
    ``point_q`` when a segment is a point (known when the expression is built). Ericson's
    closed form, as ``models.geometry.segment_segment_distance``."""
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    if point_p and point_q:
        return ca.norm_2(r)
    f = ca.dot(d2, r)
    if point_p:
        t = _clip01(f / ca.dot(d2, d2))
        return ca.norm_2(p0 - (q0 + t * d2))
    c = ca.dot(d1, r)
    if point_q:
        s = _clip01(-c / ca.dot(d1, d1))
        return ca.norm_2(p0 + s * d1 - q0)
    a, e, b = ca.dot(d1, d1), ca.dot(d2, d2), ca.dot(d1, d2)
    denom = a * e - b * b
    eps = np.finfo(float).eps
    s = ca.if_else(
        denom > eps * a * e, _clip01((b * f - c * e) / ca.fmax(denom, _DENOMINATOR_FLOOR)), 0.0
    )
    t = (b * s + f) / e
    s = ca.if_else(t < 0, _clip01(-c / a), ca.if_else(t > 1, _clip01((b - c) / a), s))
    t = _clip01(t)
    return ca.norm_2((p0 + s * d1) - (q0 + t * d2))


class RoundClearance:
    """Signed distances of every pair of round shapes of different bodies (not both fixed),
    compiled as one function of (q, T_PO).

    Parameters
    ----------
    system
        The grasped system (its chains carry the finger bodies).
    bodies
        (name, carrier, shapes) per body; non-round shapes are skipped.
    excluded
        Body-name pairs left out (they touch by construction: a link and its parent).

    Attributes
    ----------
    pairs : tuple of (str, str)
        The body names of each output entry, in order.
    radii : (P,)
        Per entry, the sum of the two shapes' radii (m).
    """

    def __init__(
        self,
        system: GraspedSystem,
        bodies: Sequence[tuple[str, Carrier, Sequence[Shape]]],
        excluded: Iterable[tuple[str, str]] = (),
    ) -> None:
        q = ca.SX.sym("q", system.n_q)
        T_vec = ca.SX.sym("T_PO", 16)
        T_PO = ca.reshape(T_vec, 4, 4)
        frames: dict[int, ca.SX] = {}

        def carrier_pose(carrier: Carrier):
            if carrier.kind == "object":
                return T_PO
            if carrier.kind == "palm":
                return ca.SX.eye(4)
            i = carrier.finger
            if i not in frames:
                frames[i] = system.fingers[i].chain.frames(q[system.theta_slice(i)])
            k = system.fingers[i].n_joints if carrier.frame is None else carrier.frame
            return frames[i][:, 4 * k : 4 * k + 4]

        entries = []  # (body, fixed, start, end, radius, is_point)
        for name, carrier, shapes in bodies:
            for shape in shapes:
                rounded = round_shape(shape)
                if rounded is None:
                    continue
                radius, half = rounded
                T = ca.mtimes(carrier_pose(carrier), ca.DM(shape.T_BS))
                axis = half * T[:3, 2]
                fixed = carrier.kind == "palm"
                start, end = T[:3, 3] - axis, T[:3, 3] + axis
                entries.append((name, fixed, start, end, radius, half == 0))
        skip = {frozenset(pair) for pair in excluded}
        distances, pairs, radii = [], [], []
        for a, b in itertools.combinations(entries, 2):
            if a[0] == b[0] or (a[1] and b[1]) or frozenset((a[0], b[0])) in skip:
                continue
            d = segment_distance(a[2], a[3], b[2], b[3], a[5], b[5])
            distances.append(d - a[4] - b[4])
            pairs.append((a[0], b[0]))
            radii.append(a[4] + b[4])
        self.pairs: tuple[tuple[str, str], ...] = tuple(pairs)
        self.radii = np.array(radii)
        output = ca.vertcat(*distances) if distances else ca.SX.zeros(0, 1)
        self._function: CompiledFunction | None = (
            compile_function(ca.Function("round_clearance", [q, T_vec], [output]))
            if distances
            else None
        )

    def __len__(self) -> int:
        return len(self.pairs)

    def distances(self, q: np.ndarray, T_PO: np.ndarray) -> np.ndarray:
        """Signed distance (m) of every pair at configuration q (n_q,) with the object at
        T_PO (4, 4), shape (P,)."""
        if self._function is None:
            return np.zeros(0)
        (d,) = self._function(q, np.asarray(T_PO, dtype=float).ravel(order="F"))
        return np.atleast_1d(d)
