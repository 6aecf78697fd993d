"""A finger's initial contact from the object point it should touch.

A user knows where each finger should touch the object, not the joint values that put it
there. Given the object's pose ``T_PO`` and the object coordinates ``u_o`` of the point, the
unknowns of finger i are its joints θ (n) and the rest of its contact coordinates, the
fingertip point ``u_f`` (2) and the contact angle ψ; they must close the extended finger
(eq. 30), ``T_PF(θ) · T_FO(u_o, u_f, ψ) = T_PO``: six equations in n + 3 unknowns, square
for a three-joint finger and redundant for more joints. ``reach`` solves them by bounded
least squares (``scipy.optimize.least_squares``, trust-region reflective) within the joint
limits and the fingertip's legal patch: first with a small pull towards a reference posture
(the user's joint guess, or the middle of each joint's range, and the middle of the patch),
which picks one solution of a redundant finger, then on the closure alone, then a
Gauss-Newton polish (``models.pose_solve``). Several starts are tried (the reference, the
patch's grid points, seeded random joint values) until one closes; the best is returned with
its remaining error, so that a point out of reach is reported with how far it is.

Residual: ``log(T_ei^{-1} T_PO)`` (m and rad, [v; ω]); its Jacobian is minus the body
Jacobian of T_ei at closure, ``[γ2(T_FO) J_chain (eq. 9), J_contact (eq. 29) for u_f, ψ]``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from hyperjump.models import se3
from hyperjump.models.chain import Chain
from hyperjump.models.contact import contact_kinematics
from hyperjump.models.pose_solve import solve_pose
from hyperjump.models.surface import ParametricSurface
from hyperjump.models.tolerances import (
    BOUNDED_START_RTOL,
    CLOSURE_TOL,
    LSQ_TOL,
    POSE_SOLVE_ACCEPT,
    REACH_BOX_RTOL,
)

#: Weight of the pull towards the reference posture in the first least-squares stage (m per
#: rad of joint or per unit of fingertip coordinate): small, it only picks one solution of a
#: redundant finger.
REACH_PULL = 1e-2

#: Starts tried before giving up (count): the reference, then the patch's grid, then seeded
#: random joint values.
REACH_STARTS = 12

#: Points per coordinate of the grid of fingertip points tried as starts (count).
REACH_GRID = 3

#: Points per coordinate of the grid searched for the nearest surface point (count).
NEAREST_GRID = 48


@dataclass(frozen=True)
class Reach:
    """The best contact found for one finger.

    Attributes
    ----------
    theta : shape (n,)
        Joint values (rad or m), within the joint limits.
    phi : shape (5,)
        Contact coordinates [u_o; u_f; ψ], u_o as given, u_f within the fingertip patch.
    translation, rotation
        The remaining closure error: |d| (m) and |ω| (rad) of ``log(T_ei^{-1} T_PO)``.
    approach
        When the finger does not reach: the least distance (m) between the object point and
        the fingertip patch over the joint ranges, whatever the surfaces' normals; 0 when it
        reaches.
    """

    theta: np.ndarray
    phi: np.ndarray
    translation: float
    rotation: float
    approach: float = 0.0

    @property
    def reached(self) -> bool:
        """True when the finger closes its chain within ``CLOSURE_TOL`` (m and rad)."""
        return max(self.translation, self.rotation) <= CLOSURE_TOL


def _box(patch: Sequence[Sequence[float]], surface: ParametricSurface) -> np.ndarray:
    """A patch ((u0, u1), (v0, v1)) clipped to the surface's own box, shape (2, 2)."""
    box = np.array(patch, dtype=float).reshape(2, 2)
    own = np.array([surface.u_range, surface.v_range])
    low, high = np.maximum(box[:, 0], own[:, 0]), np.minimum(box[:, 1], own[:, 1])
    empty = low >= high
    low[empty], high[empty] = own[empty, 0], own[empty, 1]
    return np.c_[low, high]


def nearest_point(
    surface: ParametricSurface,
    point: Sequence[float],
    patch: Sequence[Sequence[float]] | None = None,
) -> tuple[np.ndarray, float]:
    """The coordinates u (2,) of the surface point nearest to ``point`` (3,) (body frame, m),
    within ``patch`` ((u0, u1), (v0, v1)) clipped to the surface's box, and the distance (m).

    A grid search (``NEAREST_GRID`` points per coordinate) starts bounded least squares.
    """
    from scipy.optimize import least_squares

    p = np.asarray(point, dtype=float).reshape(3)
    box = _box(patch if patch is not None else (surface.u_range, surface.v_range), surface)
    us = np.linspace(box[0, 0], box[0, 1], NEAREST_GRID + 2)[1:-1]
    vs = np.linspace(box[1, 0], box[1, 1], NEAREST_GRID + 2)[1:-1]
    grid = np.array([(u, v) for u in us for v in vs])
    points = np.asarray(surface._geometry.map(len(grid))(grid.T)[0].full()).T
    start = grid[np.argmin(((points - p) ** 2).sum(axis=1))]

    geometry = surface._geometry  # u -> (f, T, K, Q, M), a CasADi function

    def residual(u: np.ndarray) -> np.ndarray:
        return np.asarray(geometry(u)[0]).ravel() - p

    def jacobian(u: np.ndarray) -> np.ndarray:
        _, T, _, _, M = geometry(u)
        return np.asarray(T)[:3, :2] * np.diag(np.asarray(M))  # [f_u, f_v]

    tolerances = {"xtol": LSQ_TOL, "ftol": LSQ_TOL, "gtol": LSQ_TOL}
    # unbounded first: the bounded solver converges slowly onto a point on the box's edge (a
    # periodic coordinate's seam); a solution just outside the box by rounding is clipped
    fit = least_squares(residual, start, jac=jacobian, method="lm", **tolerances)
    span = box[:, 1] - box[:, 0]
    outside = np.maximum(box[:, 0] - fit.x, fit.x - box[:, 1]).max(initial=0.0)
    if not (fit.success and np.all(np.isfinite(fit.x)) and outside <= REACH_BOX_RTOL * span.max()):
        fit = least_squares(
            residual, start, jac=jacobian, bounds=(box[:, 0], box[:, 1]), **tolerances
        )
    u = np.clip(fit.x, box[:, 0], box[:, 1])
    return u, float(np.linalg.norm(residual(u)))


def _psi(
    T_FO: np.ndarray,
    tip: ParametricSurface,
    u_f: np.ndarray,
    obj: ParametricSurface,
    u_o: np.ndarray,
) -> float:
    """The ψ that best aligns the contact frames at (u_o, u_f) for a pose T_FO (eq. 17)."""
    T_f = np.asarray(tip._geometry(u_f)[1])
    T_o = np.asarray(obj._geometry(u_o)[1])
    R = (_inverse(T_f) @ T_FO @ T_o)[:3, :3]  # ideally [[c, -s, 0], [-s, -c, 0], [0, 0, -1]]
    return float(np.arctan2(-(R[0, 1] + R[1, 0]), R[0, 0] - R[1, 1]))


def _inverse(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out


def _kernels(
    chain: Chain,
    object_surface: ParametricSurface,
    tip_surface: ParametricSurface,
    T_PO: np.ndarray,
    u_o: np.ndarray,
    point: np.ndarray,
) -> tuple[ca.Function, ca.Function]:
    """CasADi functions of x = [θ; u_f; ψ]: the closure (residual (6,), its Jacobian, T_ei)
    and the fingertip point's offset from the object point (3,) with its Jacobian."""
    n = chain.n_joints
    x = ca.SX.sym("x", n + 3)
    theta, u_f = x[:n], x[n : n + 2]
    T_PF = chain.forward(theta)
    T_FO, T_co, J_tilde = contact_kinematics(
        object_surface, tip_surface, ca.vertcat(ca.DM(u_o), x[n:])
    )
    J_contact = ca.mtimes(se3.gamma2(se3.inverse(T_co)), J_tilde)
    T_e = ca.mtimes(T_PF, T_FO)
    J_e = ca.horzcat(ca.mtimes(se3.gamma2(T_FO), chain.jacobian(theta)), J_contact[:, 2:])
    e = se3.log(ca.mtimes(se3.inverse(T_e), ca.DM(T_PO)))
    closure = ca.Function("closure", [x], [e, -J_e, T_e, J_e])
    tip_point = ca.mtimes(T_PF, ca.vertcat(tip_surface._geometry(u_f)[0], 1))[:3]
    offset = tip_point - ca.DM(point)
    approach = ca.Function("approach", [x], [offset, ca.jacobian(offset, x)])
    return closure, approach


def reach(
    chain: Chain,
    object_surface: ParametricSurface,
    tip_surface: ParametricSurface,
    T_PO: np.ndarray,
    u_o: Sequence[float],
    tip_patch: Sequence[Sequence[float]],
    theta_guess: Sequence[float] | None = None,
    starts: int = REACH_STARTS,
    seed: int = 0,
) -> Reach:
    """Joints and fingertip contact coordinates that put the fingertip on the object at u_o.

    Parameters
    ----------
    chain
        The finger, palm -> fingertip body frame (``T_PF``).
    object_surface, tip_surface
        The surfaces in the object and fingertip body frames.
    T_PO : shape (4, 4)
        The object's pose in the palm.
    u_o : shape (2,)
        The object coordinates of the point to touch.
    tip_patch
        The fingertip's legal patch ((u0, u1), (v0, v1)); u_f stays within it (clipped to the
        surface's box).
    theta_guess : shape (n,), optional
        A posture near the wanted one (rad or m); default the middle of each joint's range
        (0 for an unbounded side).
    starts
        How many starts to try at most (see the module docstring).
    seed
        Seed of the random starts.

    Returns
    -------
    Reach
        The best solution found; ``reached`` says whether it closes, ``approach`` how close
        the fingertip patch comes to the point at all when it does not.
    """
    from scipy.optimize import least_squares

    if starts < 1:
        raise ValueError(f"starts: expected at least 1, got {starts}")
    T_PO = np.asarray(T_PO, dtype=float)
    u_o = np.asarray(u_o, dtype=float).reshape(2)
    n = chain.n_joints
    point = (T_PO @ np.r_[np.asarray(object_surface._geometry(u_o)[0]).ravel(), 1.0])[:3]
    closure_fn, approach_fn = _kernels(chain, object_surface, tip_surface, T_PO, u_o, point)
    box = _box(tip_patch, tip_surface)
    lower = np.r_[chain.lower, box[:, 0], -math.inf]
    upper = np.r_[chain.upper, box[:, 1], math.inf]
    middle = np.where(
        np.isfinite(chain.lower) & np.isfinite(chain.upper), (chain.lower + chain.upper) / 2, 0.0
    )
    middle = np.clip(middle, chain.lower, chain.upper)
    theta_ref = middle if theta_guess is None else np.asarray(theta_guess, dtype=float)
    u_f_ref = box.mean(axis=1)
    reference = np.r_[theta_ref, u_f_ref]
    pull = np.hstack([REACH_PULL * np.eye(n + 2), np.zeros((n + 2, 1))])

    def closure(x: np.ndarray) -> np.ndarray:
        return np.asarray(closure_fn(x)[0]).ravel()

    def closure_jacobian(x: np.ndarray) -> np.ndarray:
        return np.asarray(closure_fn(x)[1])

    def pulled(x: np.ndarray) -> np.ndarray:
        return np.r_[closure(x), REACH_PULL * (x[: n + 2] - reference)]

    def pulled_jacobian(x: np.ndarray) -> np.ndarray:
        return np.vstack([closure_jacobian(x), pull])

    def inside(x: np.ndarray) -> np.ndarray:
        span = np.where(np.isfinite(upper - lower), upper - lower, 1.0)
        return np.clip(x, lower + BOUNDED_START_RTOL * span, upper - BOUNDED_START_RTOL * span)

    def start(theta: np.ndarray, u_f: np.ndarray) -> np.ndarray:
        theta = np.clip(theta, chain.lower, chain.upper)
        T_FO = _inverse(chain.forward_compiled(theta)[0]) @ T_PO
        return inside(np.r_[theta, u_f, _psi(T_FO, tip_surface, u_f, object_surface, u_o)])

    rng = np.random.default_rng(seed)
    us = np.linspace(box[0, 0], box[0, 1], REACH_GRID + 2)[1:-1]
    vs = np.linspace(box[1, 0], box[1, 1], REACH_GRID + 2)[1:-1]
    candidates = [start(theta_ref, u_f_ref)]
    candidates += [start(theta_ref, np.array([u, v])) for u in us for v in vs]
    finite_low = np.where(np.isfinite(chain.lower), chain.lower, -math.pi)
    finite_high = np.where(np.isfinite(chain.upper), chain.upper, math.pi)
    while len(candidates) < starts:
        candidates.append(start(rng.uniform(finite_low, finite_high), u_f_ref))
    tolerances = {"xtol": LSQ_TOL, "ftol": LSQ_TOL, "gtol": LSQ_TOL}

    best: Reach | None = None
    for x0 in candidates[:starts]:
        fit = least_squares(pulled, x0, jac=pulled_jacobian, bounds=(lower, upper))
        fit = least_squares(
            closure, fit.x, jac=closure_jacobian, bounds=(lower, upper), **tolerances
        )
        x = fit.x
        polished, error = solve_pose(
            lambda x: np.asarray(closure_fn(x)[2]),
            lambda x: np.asarray(closure_fn(x)[3]),
            T_PO,
            x,
        )
        if error <= POSE_SOLVE_ACCEPT and np.all(polished >= lower) and np.all(polished <= upper):
            x = polished
        e = closure(x)
        found = Reach(
            x[:n], np.r_[u_o, x[n:]], float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        )
        if best is None or math.hypot(found.translation, found.rotation) < math.hypot(
            best.translation, best.rotation
        ):
            best = found
        if best.reached:
            return best
    # out of reach: how close the fingertip patch comes to the point at all (position only)
    closest = math.inf
    for x0 in candidates[: max(1, starts // 4)]:
        fit = least_squares(
            lambda x: np.asarray(approach_fn(x)[0]).ravel(),
            x0,
            jac=lambda x: np.asarray(approach_fn(x)[1]),
            bounds=(lower, upper),
        )
        closest = min(closest, float(np.linalg.norm(np.asarray(approach_fn(fit.x)[0]))))
    return dataclasses.replace(best, approach=closest)
