"""Frictional form closure with a signed quality margin (paper §3.2, generalized joint limit (iii)).

A grasp is in *force closure* when the contact forces, each inside its friction model, can
balance every external wrench on the object. With the contacts' friction sets linearised to
finitely many *primitive wrenches* w_1..w_k (each for a unit normal force), this holds exactly
when the origin is an interior point of conv{w_1..w_k} (equivalently the w_j positively span
R^6).

Conventions
-----------
* Wrenches are **[f; τ]** (force first), on the object, in the object body frame, about the
  object frame origin. Torques are divided by a characteristic length L (m), so every entry
  has the unit of a force; the primitives are for a unit (1 N) normal force, so the hull is the
  set of wrenches reachable with a summed normal force of at most 1 N (Ferrari and Canny's
  L1 grasp wrench space).
* ``T_contacts[i]`` is the object contact frame C_co_i in the object body frame: its origin is
  the contact point, its z axis the object's **outward** normal, x and y tangent. A finger
  pushes on the object along -z.

The margin is the Ferrari-Canny ε: the radius of the largest ball centred at the origin inside
the hull, when the origin is inside; minus the Euclidean distance from the origin to the hull
when it is outside (0 when the origin lies on the boundary or the hull is flat through it).
It is continuous and changes sign exactly on the closure boundary, so an integrator can locate
the event. Its unit is N of wrench per N of summed normal force (dimensionless).

Algorithms (chosen by measurement, see ``benchmarks/bench_limits_parts.py``)
-------------------------------------------------------------------------------
* ``method="support"`` (default): an exact expanding-polytope search. A subset of the
  primitives is grown by the support point beyond the facet of its hull closest to the origin
  until that facet (distance d, unit normal u) is also a supporting hyperplane of the whole
  set, max_j u·w_j ≤ d + ``SUPPORT_TOL``. Then ε(subset) ≤ ε ≤ max_j u·w_j gives ε = d.
  It runs compiled (``support_search.c``, built once like the kernels): the subset hull is
  its own incremental (beneath-beyond) hull of simplicial facets, which it checks (closed,
  every point beneath every facet) before it returns a margin. Measured side by side, a cold
  call for the baton's grasp (24 primitives) takes 1/9 of the time of the same search over
  qhull hulls and 1/33 of the full 6-D hull's (434 facets); for the four-finger ball's grasp
  (32 primitives, 31 in the final subset) 1/8 and 1/6. Where it has a numerical doubt (a
  nearly degenerate facet, a check that fails), where the set is affinely flat, or without a
  C compiler, the same search over qhull hulls of the subset (rebuilt each step, several
  support points at a time) decides, and the full hull after a qhull error. ``hint`` (the
  previous result's ``support``) warm-starts either.
* ``method="hull"``: the full scipy.spatial.ConvexHull (qhull) of all primitives.
* ``lp_closure``: the decision alone as a linear program (scipy.optimize.linprog, HiGHS):
  rank 6 and W λ = 0 with every λ_j ≥ 1. Slower (~1.5 ms) and gives no ε; kept as a second
  route for tests.
* The distance outside the hull comes from Wolfe's minimum-norm-point algorithm.
"""

from __future__ import annotations

import ctypes
import functools
import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linprog
from scipy.spatial import ConvexHull, QhullError

from hyperjump.models.compiled import compile_source
from hyperjump.models.contact_types import ContactType
from hyperjump.models.tolerances import (
    FLAT_TOL,
    HULL_DEGENERATE_RTOL,
    HULL_PLANE_TOL,
    HULL_VERIFY_TOL,
    HULL_VISIBLE_TOL,
    RANK_RTOL,
    ROTATION_TOL,
    SUPPORT_TOL,
    WOLFE_RTOL,
    WOLFE_WEIGHT_TOL,
)
from hyperjump.models.tolerances import FORCE_CLOSURE_TOL as MARGIN_TOL
from hyperjump.models.validation import numerical_rank

logger = logging.getLogger(__name__)

#: Unit of ``ForceClosureResult.margin``.
MARGIN_UNIT = "N/N (wrench, torques divided by L, per N of summed normal force)"
#: Iteration cap of the support search and of Wolfe's algorithm, per primitive (count).
_ITERATIONS_PER_POINT = 20

#: Qhull's options for the support search's subset hulls: Q0, no pre-merging of facets, is
#: about 3.5x faster in six dimensions (1.6 ms against 5.6 ms for a 24-wrench grasp) and gives
#: the same facets' offsets to rounding; where it meets a precision error, qhull raises and
#: the full hull with its default merging decides (``wrench_closure``).
_SUBSET_HULL_OPTIONS = "Q0"

#: The support search adds the support points beyond this many of the subset hull's facets
#: closest to the origin at each step (count): the closest facet's decides, the others' save
#: rebuilding the hull (1.4-2.3x fewer hulls on the bundled grasps, cold).
_SUPPORT_BATCH = 6

_DIRECTIONS = np.vstack([np.eye(6), -np.eye(6)])


@dataclass(frozen=True)
class ForceClosureResult:
    """Outcome of a force-closure test.

    Attributes
    ----------
    is_closure
        True when the origin is strictly inside the primitive-wrench hull (margin > MARGIN_TOL).
    margin
        Signed Ferrari-Canny margin: ε > 0 inside, minus the distance to the hull outside.
    margin_unit
        The unit of ``margin`` (``MARGIN_UNIT``).
    rank
        Rank of the (6, k) primitive-wrench matrix; below 6 is never closure.
    n_wrenches
        Number k of primitive wrenches.
    method
        How the answer was obtained: "support", "hull", "hull-QJ" (joggled fallback after a
        qhull precision error), "bound" (``above`` was given and exceeded: ``margin`` is a lower
        bound), "rank-deficient", "flat", "separated" (the origin is outside)
        or "qhull-error" (every qhull attempt failed: reported not closure, with its rank).
    support
        Column indices of the final subset of the support search (the hull vertices for
        ``method="hull"``); pass it back as ``hint`` to warm-start the next call.
    """

    is_closure: bool
    margin: float
    margin_unit: str
    rank: int
    n_wrenches: int
    method: str
    support: tuple[int, ...] = ()


def _per_contact(value: ArrayLike, m: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(m, float(arr))
    if arr.shape != (m,):
        raise ValueError(f"expected {name} to be a float or of shape ({m},), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
        raise ValueError(f"expected {name} finite and >= 0, got {arr.tolist()}")
    return arr


def check_contact_frames(T_contacts: ArrayLike) -> np.ndarray:
    """Validate contact frames and return them as a float array of shape (m, 4, 4).

    Raises
    ------
    ValueError
        If the shape is not (m, 4, 4) with m ≥ 1, an entry is not finite, the bottom row is
        not (0, 0, 0, 1) or a rotation is not proper orthonormal within ``ROTATION_TOL``.
    """
    T = np.asarray(T_contacts, dtype=float)
    if T.ndim != 3 or T.shape[1:] != (4, 4) or T.shape[0] < 1:
        raise ValueError(f"expected T_contacts of shape (m, 4, 4) with m >= 1, got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ValueError("expected finite contact frames, got NaN or inf")
    if np.any(np.abs(T[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])) > ROTATION_TOL):
        raise ValueError("expected the bottom row of every contact frame to be (0, 0, 0, 1)")
    R = T[:, :3, :3]
    err = np.abs(np.einsum("mji,mjk->mik", R, R) - np.eye(3)).max(axis=(1, 2))
    bad = np.flatnonzero((err > ROTATION_TOL) | (np.linalg.det(R) < 0.0))
    if bad.size:
        raise ValueError(
            f"expected proper rotations (R^T R = I, det R = +1) in contact frames {bad.tolist()}"
        )
    return T


@functools.lru_cache(maxsize=256)
def _local_generators(
    contact_type: ContactType, mu: float, gamma: float, bending: float, n_edges: int
) -> np.ndarray:
    """Primitive [f; m] in contact axes for a unit normal force, m about the contact point.

    Returns a read-only array of shape (6, k_i): force (N) along -z plus friction, moment
    (N·m) in contact axes. Cached: the planner calls this with the same few parameter sets.
    """
    if contact_type is ContactType.FREE or mu == 0.0:
        forces = np.array([[0.0], [0.0], [-1.0]])
    else:
        angles = 2.0 * np.pi * np.arange(n_edges) / n_edges
        forces = np.vstack([mu * np.cos(angles), mu * np.sin(angles), -np.ones(n_edges)])
    if contact_type in (ContactType.FREE, ContactType.POINT_WITH_FRICTION):
        bounds = (0.0, 0.0, 0.0)
    elif contact_type is ContactType.SOFT_FINGER:
        bounds = (0.0, 0.0, gamma)
    elif contact_type is ContactType.RIGID_CONFORMING:
        bounds = (bending, bending, gamma)
    else:
        raise ValueError(f"expected a ContactType other than ADHESIVE here, got {contact_type}")
    # All sign combinations of the non-zero moment bounds (one zero moment if none).
    moments = np.zeros((3, 1))
    for axis, bound in enumerate(bounds):
        if bound > 0.0:
            plus, minus = moments.copy(), moments.copy()
            plus[axis], minus[axis] = bound, -bound
            moments = np.hstack([plus, minus])
    k_f, k_m = forces.shape[1], moments.shape[1]
    out = np.vstack([np.repeat(forces, k_m, axis=1), np.tile(moments, (1, k_f))])
    out.setflags(write=False)
    return out


def _hat(p: np.ndarray) -> np.ndarray:
    """The cross-product matrices of points p (..., 3): (..., 3, 3), p̂ x = p × x."""
    out = np.zeros((*p.shape[:-1], 3, 3))
    out[..., 0, 1], out[..., 0, 2] = -p[..., 2], p[..., 1]
    out[..., 1, 0], out[..., 1, 2] = p[..., 2], -p[..., 0]
    out[..., 2, 0], out[..., 2, 1] = -p[..., 1], p[..., 0]
    return out


@dataclass(frozen=True, eq=False)
class WrenchModel:
    """The friction model of a grasp's contacts, checked once: contact frames -> primitive
    wrenches (``wrenches``; :func:`primitive_wrenches` and :func:`force_closure` take it).

    Build it with :meth:`of`: the friction parameters, their defaults and their checks.

    Attributes
    ----------
    generators : tuple of (6, k_i) arrays
        Per contact, its primitive [f; m] in contact axes for a unit normal force
        (``_local_generators``); None for an ADHESIVE contact.
    characteristic_length
        L (m), or None: the largest distance of a contact point from the object origin.
    """

    generators: tuple[np.ndarray | None, ...]
    characteristic_length: float | None

    @classmethod
    def of(
        cls,
        contact_types: Sequence[ContactType],
        mu: ArrayLike,
        torsional_mu: ArrayLike = 0.0,
        n_edges: int = 8,
        characteristic_length: float | None = None,
        bending_length: ArrayLike | None = None,
    ) -> WrenchModel:
        """The friction model of m = len(contact_types) contacts.

        Parameters
        ----------
        contact_types : sequence of ContactType, length m
        mu : float or array_like, shape (m,)
            Coulomb friction coefficients (dimensionless, ≥ 0).
        torsional_mu : float or array_like, shape (m,)
            Torsional friction length γ (m, ≥ 0): |τ_n| ≤ γ f_n. Used by SOFT_FINGER and
            RIGID_CONFORMING.
        n_edges : int
            Edges of the pyramid inscribed in each Coulomb cone (≥ 3). Its vertices lie on the
            cone, so the linearised set is inside the true one and a "closure" answer is never
            wrong. Pyramids nest when n_edges doubles (4 ⊂ 8 ⊂ 16), not in general.
        characteristic_length : float, optional
            L (m, > 0) dividing the torques. Default: the largest distance of a contact point
            from the object origin (Ferrari-Canny's choice). The closure decision does not
            depend on L; the margin does, so pass a fixed L (e.g. the object size) along a
            trajectory.
        bending_length : float or array_like, shape (m,), optional
            Bound b (m, ≥ 0) on the bending moments of RIGID_CONFORMING: |τ_x|, |τ_y| ≤ b f_n.
            Default: ``torsional_mu``. A conforming patch can only bend as far as its centre of
            pressure stays inside the patch, so b is the patch half-width a; for uniform
            pressure on a disc γ = (2/3) μ a, so γ ≤ a whenever μ ≤ 1.5 and the default is
            conservative.

        Raises
        ------
        ValueError
            On a value that is not a ContactType, a coefficient of the wrong shape, not finite
            or negative, n_edges < 3 or L ≤ 0.
        """
        types = list(contact_types)
        if not types or not all(isinstance(t, ContactType) for t in types):
            raise ValueError(f"expected ContactType values, got {types!r}")
        m = len(types)
        mus = _per_contact(mu, m, "mu")
        gammas = _per_contact(torsional_mu, m, "torsional_mu")
        bends = (
            gammas if bending_length is None else _per_contact(bending_length, m, "bending_length")
        )
        if isinstance(n_edges, bool) or not isinstance(n_edges, int | np.integer) or n_edges < 3:
            raise ValueError(f"expected an integer n_edges >= 3, got {n_edges!r}")
        L = None
        if characteristic_length is not None:
            L = float(characteristic_length)
            if not np.isfinite(L) or L <= 0.0:
                raise ValueError(f"expected characteristic_length finite and > 0 (m), got {L}")
        generators = tuple(
            None
            if ctype is ContactType.ADHESIVE
            else _local_generators(
                ctype, float(mus[i]), float(gammas[i]), float(bends[i]), int(n_edges)
            )
            for i, ctype in enumerate(types)
        )
        return cls(generators, L)

    @property
    def m(self) -> int:
        """The number of contacts."""
        return len(self.generators)

    def wrenches(self, T: np.ndarray) -> np.ndarray:
        """The primitive wrenches of contact frames T (m, 4, 4), which are trusted: checked by
        the caller (:func:`primitive_wrenches`) or built by a kernel.

        Returns
        -------
        numpy.ndarray, shape (6, k)
            Columns [f; τ/L] in the object frame, about the object origin, for unit normal
            force (N). Per contact, with n = n_edges (n = 1 when μ = 0):

            * FREE: the normal force -z only (1 column);
            * POINT_WITH_FRICTION: the n pyramid edges -z + μ (cos α_j x + sin α_j y);
            * SOFT_FINGER: each edge combined with a moment ±γ about z (2n columns), i.e. the
              decoupled model |f_t| ≤ μ f_n and |τ_n| ≤ γ f_n (Murray, Li and Sastry §5.2),
              linearised by the product of the inscribed polygon and the torsion interval;
            * RIGID_CONFORMING: each edge with moments (±b, ±b, ±γ) about (x, y, z)
              (8n columns);
            * ADHESIVE: bilateral, any wrench: ±e_k on the 6 axes of the scaled wrench space,
              magnitude 1 N (12 columns), independent of where the contact is.
        """
        if T.shape != (self.m, 4, 4):
            raise ValueError(f"expected T_contacts of shape ({self.m}, 4, 4), got {T.shape}")
        L = self.characteristic_length
        if L is None:
            L = float(np.linalg.norm(T[:, :3, 3], axis=1).max())
            if L <= 0.0:
                raise ValueError(
                    "expected characteristic_length: every contact point is at the object origin"
                )
        first = self.generators[0]
        if first is not None and all(g is first for g in self.generators):
            # one friction model for every contact (the usual case): all at once
            both = _placed(first, T[:, :3, :3], T[:, :3, 3], L)  # (m, 6, k)
            return both.transpose(1, 0, 2).reshape(6, -1)
        columns = []
        for i, local in enumerate(self.generators):
            if local is None:
                columns.append(_DIRECTIONS.T.copy())
                continue
            columns.append(_placed(local, T[i, :3, :3], T[i, :3, 3], L))
        return np.hstack(columns)


def _placed(local: np.ndarray, R: np.ndarray, p: np.ndarray, L: float) -> np.ndarray:
    """A contact's primitive wrenches [f; τ/L] in the object frame, about its origin.

    Parameters
    ----------
    local : (6, k)
        The primitive [f; m] in contact axes (``_local_generators``; N, N·m).
    R : (..., 3, 3)
        The contact axes in the object frame.
    p : (..., 3)
        The contact point in the object frame (m).
    L
        The characteristic length (m).

    Returns
    -------
    (..., 6, k)
        f = R f_local and τ = p × f + R m_local, torques divided by L.
    """
    f = R @ local[:3]
    tau = _hat(p) @ f + R @ local[3:]
    return np.concatenate([f, tau / L], axis=-2)


def primitive_wrenches(T_contacts: ArrayLike, model: WrenchModel) -> np.ndarray:
    """Primitive contact wrenches on the object, torques scaled by 1/L.

    Parameters
    ----------
    T_contacts : array_like, shape (m, 4, 4)
        Contact frames C_co_i in the object body frame (origin at the contact point in m, z the
        outward normal of the object).
    model
        The friction model of the m contacts (:meth:`WrenchModel.of`).

    Returns
    -------
    numpy.ndarray, shape (6, k)
        :meth:`WrenchModel.wrenches` of the checked frames.

    Raises
    ------
    ValueError
        On frames that ``check_contact_frames`` rejects or not the model's m.
    """
    return model.wrenches(check_contact_frames(T_contacts))


def _check_wrenches(W: ArrayLike) -> np.ndarray:
    arr = np.asarray(W, dtype=float)
    if arr.ndim != 2 or arr.shape[0] != 6 or arr.shape[1] < 1:
        raise ValueError(f"expected wrenches of shape (6, k) with k >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("expected finite wrenches, got NaN or inf")
    return arr


def min_norm_point(W: ArrayLike) -> tuple[np.ndarray, float]:
    """The point of conv(columns of W) closest to the origin (Wolfe's algorithm, 1976).

    Parameters
    ----------
    W : array_like, shape (d, k)

    Returns
    -------
    x : numpy.ndarray, shape (d,)
        The minimum-norm point of the hull.
    distance : float
        |x|, in the unit of W.
    """
    arr = np.asarray(W, dtype=float)
    if arr.ndim != 2 or arr.shape[1] < 1:
        raise ValueError(f"expected points of shape (d, k) with k >= 1, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("expected finite points, got NaN or inf")
    P = arr.T
    sq = np.einsum("ij,ij->i", P, P)
    scale = max(float(sq.max()), np.finfo(float).tiny)
    support = [int(np.argmin(sq))]
    lam = np.ones(1)
    x = P[support[0]].copy()
    for _ in range(_ITERATIONS_PER_POINT * P.shape[0]):
        dots = P @ x
        j = int(np.argmin(dots))
        if x @ x - dots[j] <= WOLFE_RTOL * scale or j in support:
            break
        support.append(j)
        lam = np.append(lam, 0.0)
        # Each minor cycle drops at least one point of the support, so it ends within
        # len(support) cycles in exact arithmetic; the cap guards against rounding (huge
        # friction, nearly dependent points), where theta can come out 0 or NaN.
        for _minor in range(len(support) + 1):
            Ps = P[support]
            n = len(support)
            A = np.ones((n + 1, n + 1))
            A[:n, :n] = Ps @ Ps.T
            A[n, n] = 0.0
            rhs = np.zeros(n + 1)
            rhs[n] = 1.0
            a = np.linalg.lstsq(A, rhs, rcond=None)[0][:n]
            if np.all(a > WOLFE_WEIGHT_TOL):
                lam = a
                break
            mask = (a <= WOLFE_WEIGHT_TOL) & (lam - a > 0.0)
            theta = float(np.min(lam[mask] / (lam[mask] - a[mask]))) if mask.any() else 0.0
            lam = lam + theta * (a - lam)
            keep = lam > WOLFE_WEIGHT_TOL
            if not keep.any():
                keep[int(np.argmax(np.nan_to_num(lam, nan=-np.inf)))] = True
            support = [s for s, k in zip(support, keep, strict=True) if k]
            total = float(lam[keep].sum())
            if not (math.isfinite(total) and total > 0.0):  # rounding broke the weights
                support, lam = support[:1], np.ones(1)
                break
            lam = lam[keep] / total
        else:
            logger.debug("min_norm_point: minor-cycle cap reached")
        x = lam @ P[support]
    else:
        logger.warning("min_norm_point: iteration cap reached; distance may be inexact")
    return x, float(np.linalg.norm(x))


def lp_closure(W: ArrayLike) -> bool:
    """Force-closure decision by linear programming (a second route; no margin).

    The origin is interior to conv(W) iff rank W = 6 and W λ = 0 has a solution with every
    λ_j > 0; by scaling, λ_j ≥ 1. Solved as a feasibility LP with HiGHS.

    Parameters
    ----------
    W : array_like, shape (6, k)
    """
    W = _check_wrenches(W)
    if numerical_rank(W) < 6:
        return False
    k = W.shape[1]
    res = linprog(np.zeros(k), A_eq=W, b_eq=np.zeros(6), bounds=(1.0, None), method="highs")
    if res.status not in (0, 2):
        raise RuntimeError(f"linprog failed: {res.message}")
    return bool(res.status == 0)


def _principal_supports(P: np.ndarray) -> list[int]:
    """The rows of P (k, 6) farthest along ± each principal axis of the set (the right singular
    vectors of the centred rows): at most 12 extreme points, affinely spanning every direction
    in which the set is not flat (the supports along ±e_k can miss one: the baton's grasp)."""
    axes = np.linalg.svd(P - P.mean(axis=0), full_matrices=False)[2]
    along = P @ axes.T
    return list(
        dict.fromkeys([*np.argmax(along, axis=0).tolist(), *np.argmin(along, axis=0).tolist()])
    )


def _initial_subset(P: np.ndarray, hint: Sequence[int] | None) -> list[int] | None:
    """Indices of an affinely full-rank subset of the rows of P, or None if P is flat.

    Starts from ``hint`` (valid indices only) or else the supports along ± the principal axes
    of the set (``_principal_supports``).
    """
    idx = [] if hint is None else [int(j) for j in dict.fromkeys(hint) if 0 <= int(j) < len(P)]
    if len(idx) < 7:
        idx = list(dict.fromkeys(idx + _principal_supports(P)))
    for _ in range(7):
        Q = P[idx] - P[idx].mean(axis=0)
        s = np.linalg.svd(Q, compute_uv=False)  # the rank first: it is usually 6 at once
        r = int(np.sum(s > RANK_RTOL * max(float(s[0]), np.finfo(float).tiny)))
        if r == 6:
            return idx
        vt = np.linalg.svd(Q)[2]
        grew = False
        for v in vt[r:]:
            proj = P @ v
            if proj.max() - proj.min() <= FLAT_TOL:
                continue
            for j in (int(np.argmax(proj)), int(np.argmin(proj))):
                if j not in idx:
                    idx.append(j)
                    grew = True
        if not grew:
            return None
    return None


def _support_search(
    P: np.ndarray, hint: Sequence[int] | None, above: float = math.inf
) -> tuple[float | None, str, tuple[int, ...]]:
    """Exact ε by growing a subset hull; (None, reason, ...) when the origin is not inside.

    A subset's hull lies inside the whole hull, so its ε is a lower bound of the whole's: the
    search stops with (that bound, "bound", ...) once it exceeds ``above``."""
    idx = _initial_subset(P, hint)
    if idx is None:
        return None, "flat", ()
    # The subset hull is rebuilt each step: scipy's incremental qhull (add_points) was ~1.7x
    # faster here but segfaulted on nearly degenerate wrench sets (scipy 1.17).
    for _ in range(_ITERATIONS_PER_POINT * P.shape[0]):
        equations = ConvexHull(P[idx], qhull_options=_SUBSET_HULL_OPTIONS).equations
        normals, offsets = equations[:, :6], -equations[:, 6]
        k = int(np.argmin(offsets))
        d, u = float(offsets[k]), normals[k]
        values = P @ u
        j = int(np.argmax(values))
        h = float(values[j])
        if d <= MARGIN_TOL:
            # The origin is not inside the subset hull: grow it beyond facet k, or stop.
            if h <= MARGIN_TOL:
                return None, "separated", tuple(idx)
        elif h - d <= SUPPORT_TOL:
            return d, "support", tuple(idx)
        elif d > above:
            return d, "bound", tuple(idx)
        if j in idx:
            logger.debug("support search: support point already in subset (roundoff)")
            return (d, "support", tuple(idx)) if d > MARGIN_TOL else (None, "separated", ())
        idx.append(j)
        # the support points beyond the next closest facets join too: fewer hulls to build
        # (the four-finger ball's grasp: 9 instead of 21, cold)
        nearest = np.argsort(offsets)[1:_SUPPORT_BATCH]
        beyond = P @ normals[nearest].T  # (k, batch): every point's value along each normal
        for col, jf in enumerate(np.argmax(beyond, axis=0).tolist()):
            if beyond[jf, col] - offsets[nearest[col]] > SUPPORT_TOL and jf not in idx:
                idx.append(jf)
    raise RuntimeError("support search did not terminate")


def _principal_bound(P: np.ndarray, above: float) -> float | None:
    """ε of the hull of the principal supports alone (at most 12 points: cheap) when it
    exceeds ``above`` (and ``MARGIN_TOL``): a lower bound of the whole hull's; else None (also
    when those points are affinely flat: qhull says so, and the exact search decides)."""
    idx = _principal_supports(P)
    if len(idx) < 7:
        return None
    try:
        hull = ConvexHull(P[idx], qhull_options=_SUBSET_HULL_OPTIONS)
    except QhullError:
        return None
    d = float(np.min(-hull.equations[:, 6]))
    return d if d > max(above, MARGIN_TOL) else None


def _full_hull(P: np.ndarray, options: str | None) -> tuple[float | None, str, tuple[int, ...]]:
    """ε from the full hull. ``options="QJ"`` joggles the input (a fallback after a qhull
    precision error): facets are then simplicial and ε is exact to ~1e-11 relative."""
    hull = ConvexHull(P, qhull_options=options)
    eps = float(np.min(-hull.equations[:, 6]))
    vertices = tuple(int(v) for v in hull.vertices)
    how = "hull" if options is None else f"hull-{options}"
    return (eps, how, vertices) if eps > MARGIN_TOL else (None, "separated", vertices)


#: The compiled search's answers (``models/support_search.c``, its ``HJ_`` codes).
_SUPPORT, _BOUND, _SEPARATED = 0, 1, 2
#: Its tolerances, in the order of ``hj_support_search``'s ``tols`` (packed doubles).
_COMPILED_TOLS = np.array(
    [
        HULL_DEGENERATE_RTOL,
        HULL_DEGENERATE_RTOL,
        HULL_VISIBLE_TOL,
        SUPPORT_TOL,
        MARGIN_TOL,
        HULL_VERIFY_TOL,
        HULL_PLANE_TOL,
    ]
).tobytes()


@functools.cache
def _compiled_search() -> Callable[..., int] | None:
    """``hj_support_search`` of ``support_search.c``, compiled once (cached like the
    kernels); None without a C compiler (the qhull search decides then)."""
    instead = "form closure uses qhull's hulls"
    try:
        source = Path(__file__).with_name("support_search.c").read_text()
    except OSError as error:  # an installation without the package's data
        logger.warning("the support search's C source is missing (%s): %s", error, instead)
        return None
    library = compile_source("support_search", source, instead)
    if library is None:
        return None
    function = library.hj_support_search
    function.restype = ctypes.c_int
    pointer, integer = ctypes.c_void_p, ctypes.c_int
    function.argtypes = [pointer, integer, pointer, integer, ctypes.c_double, pointer]
    function.argtypes += [integer, pointer, pointer, pointer]
    return function


def _compiled_support_search(
    P: np.ndarray, hint: Sequence[int] | None, above: float
) -> tuple[int, float, tuple[int, ...]] | None:
    """The support search of ``_support_search`` with the compiled search's own incremental
    hull: (code, ε or its bound, the subset hull's points), or None where it has a numerical
    doubt, the set is flat, or there is no compiler (then the qhull search decides)."""
    search = _compiled_search()
    if search is None:
        return None
    k = len(P)
    # bytes and ctypes buffers: numpy's .ctypes.data costs ~5 µs a call, the search ~25 µs
    start = b"" if hint is None else np.asarray(hint, dtype=np.intc).tobytes()
    subset = (ctypes.c_int * k)()
    eps, n_subset = ctypes.c_double(), ctypes.c_int()
    code = search(
        np.asarray(P, dtype=float).tobytes(),  # row-major, whatever P's layout
        k,
        start,
        len(start) // ctypes.sizeof(ctypes.c_int),
        above,
        _COMPILED_TOLS,
        _ITERATIONS_PER_POINT * k,
        ctypes.byref(eps),
        subset,
        ctypes.byref(n_subset),
    )
    if code not in (_SUPPORT, _BOUND, _SEPARATED):
        logger.debug("compiled support search: code %d, qhull decides", code)
        return None
    return code, eps.value, tuple(subset[: n_subset.value])


def _proves_rank_6(W: np.ndarray, eps: float) -> bool:
    """Whether a ball of radius ε inside the hull of W's columns proves rank 6 by
    ``numerical_rank``'s test without its SVD: it gives σ_min(W) ≥ ε, and σ_max(W) ≤ |W|_F."""
    return eps > RANK_RTOL * float(np.sqrt(np.einsum("ij,ij->", W, W)))


def _not_closure(
    W: np.ndarray, rank: int, how: str, support: tuple[int, ...]
) -> ForceClosureResult:
    """The result for an origin outside the hull (or on it): minus its distance from the hull
    (Wolfe's minimum-norm point)."""
    distance = min_norm_point(W)[1]
    return ForceClosureResult(False, -distance, MARGIN_UNIT, rank, W.shape[1], how, support)


def wrench_closure(
    W: ArrayLike,
    method: Literal["support", "hull"] = "support",
    hint: Sequence[int] | None = None,
    above: float = math.inf,
) -> ForceClosureResult:
    """Force closure and the signed Ferrari-Canny margin of a primitive-wrench set.

    Parameters
    ----------
    W : array_like, shape (6, k)
        Primitive wrenches [f; τ/L] (N) for unit normal force.
    method : {"support", "hull"}
        Exact support search over growing subset hulls, or the full qhull hull.
    hint : sequence of int, optional
        Column indices to start the support search from, e.g. ``result.support`` of the
        previous integration step (a warm start; the answer does not depend on it).
    above : float, optional
        Only whether the margin exceeds this is wanted (a decision, or the tightest of several
        limits): the support search stops as soon as a subset of the wrenches shows it does,
        and the margin returned is then that lower bound (``method="bound"``); a margin that
        does not exceed ``above`` is exact.

    Returns
    -------
    ForceClosureResult
    """
    W = _check_wrenches(W)
    if method not in ("support", "hull"):
        raise ValueError(f"expected method 'support' or 'hull', got {method!r}")
    k = W.shape[1]
    P = W.T
    compiled = _compiled_support_search(P, hint, above) if method == "support" else None
    if compiled is not None:
        code, eps, support = compiled
        if code == _SEPARATED:
            rank = numerical_rank(W)
            if rank < 6:
                return _not_closure(W, rank, "rank-deficient", ())
            return _not_closure(W, rank, "separated", support)
        if _proves_rank_6(W, eps):
            how = "support" if code == _SUPPORT else "bound"
            return ForceClosureResult(True, eps, MARGIN_UNIT, 6, k, how, support)
    # a decision: the few principal supports often show it before a warm start's larger
    # subset (often every wrench) is hulled
    bound = _principal_bound(P, above) if math.isfinite(above) and method == "support" else None
    if bound is not None and _proves_rank_6(W, bound):
        return ForceClosureResult(True, bound, MARGIN_UNIT, 6, k, "bound", ())
    rank = numerical_rank(W)
    if rank < 6:
        return _not_closure(W, rank, "rank-deficient", ())
    if bound is not None:
        return ForceClosureResult(True, bound, MARGIN_UNIT, rank, k, "bound", ())
    attempts = [("support", None)] if method == "support" else []
    attempts += [("hull", None), ("hull", "QJ")]
    eps, how, support = None, "qhull-error", ()
    for name, options in attempts:
        try:
            if name == "support":
                eps, how, support = _support_search(P, hint, above)
            else:
                eps, how, support = _full_hull(P, options)
            break
        except QhullError as err:
            first_line = str(err).splitlines()[0]
            # the support search's unmerged hulls may meet rounding: the full hull decides
            log = logger.debug if name == "support" else logger.warning
            log("qhull (%s, %s) failed on a rank-%d set: %s", name, options, rank, first_line)
            eps, how, support = None, "qhull-error", ()
    if eps is None:
        return _not_closure(W, rank, how, support)
    return ForceClosureResult(True, eps, MARGIN_UNIT, rank, k, how, support)


def force_closure(
    T_contacts: ArrayLike,
    model: WrenchModel,
    method: Literal["support", "hull"] = "support",
    hint: Sequence[int] | None = None,
    above: float = math.inf,
) -> ForceClosureResult:
    """Frictional form closure of a grasp with its signed margin.

    Parameters are those of :func:`primitive_wrenches` (frames (m, 4, 4) in m, the friction
    model of :meth:`WrenchModel.of`) plus ``method``, ``hint`` and ``above`` of
    :func:`wrench_closure`.

    Returns
    -------
    ForceClosureResult
        ``is_closure``, ``margin`` (ε > 0 inside, minus the distance outside, in
        ``MARGIN_UNIT``), ``rank``, ``n_wrenches`` and ``method``.
    """
    W = primitive_wrenches(T_contacts, model)
    return wrench_closure(W, method=method, hint=hint, above=above)
