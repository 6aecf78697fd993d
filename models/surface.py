"""Coordinate patches (f, U) of surfaces and their geometry (paper §2.3, eqs. 12, 20-22).

A surface is given by a map f(u, v) -> R^3 (in the body frame of the object or fingertip it
belongs to) on an open box U = (u_min, u_max) × (v_min, v_max). The coordinates must be
*orthogonal* (Definition 2, f_u · f_v = 0) and *right-handed* (f_u × f_v points out of the
body). Everything else comes from CasADi differentiation of f:

* the Gauss frame (eq. 12): x = f_u/|f_u|, y = f_v/|f_v|, z = x × y, origin f(u);
* the curvature K = [x, y]^T [z_u/|f_u|, z_v/|f_v|] (eq. 20), 2x2;
* the torsion Q = y^T [x_u/|f_u|, x_v/|f_v|] (eq. 21), 1x2;
* the metric M = diag(|f_u|, |f_v|) (eq. 22), 2x2.

Each method accepts ``u`` as a length-2 array (numpy output) or a CasADi symbol (symbolic
output for code generation and the optimiser).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from hyperjump.models.compiled import structure_digest
from hyperjump.models.expression import evaluate
from hyperjump.models.symbolic import as_column, numeric_or_symbolic
from hyperjump.models.tolerances import DEGENERACY_TOL, ORTHOGONALITY_TOL

#: Points per coordinate at which a new parametrisation is checked for orthogonality and
#: degeneracy (a grid inside U, away from its edges by ``_CHECK_MARGIN`` of its width).
_CHECK_POINTS = 9
_CHECK_MARGIN = 0.02


def _check_range(value: Any, name: str) -> tuple[float, float]:
    try:
        low, high = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected (min, max), got {value!r}") from None
    if math.isnan(low) or math.isnan(high) or not low < high:
        raise ValueError(f"{name}: expected min < max, got ({low}, {high})")
    if not (math.isfinite(low) and math.isfinite(high)):
        raise ValueError(f"{name}: expected a finite range, got ({low}, {high})")
    return low, high


def _check_positive(value: Any, name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a positive number, got {value!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise ValueError(f"{name}: expected a positive finite number, got {x}")
    return x


class ParametricSurface:
    """A surface patch (f, U) with right-handed orthogonal coordinates (Definitions 1-3).

    Parameters
    ----------
    f
        Either a callable ``(u, v) -> (x, y, z)`` working on CasADi symbols, or a sequence of
        three expression strings in ``u`` and ``v`` (see ``models.expression``; parsed safely,
        never ``eval``'d). Lengths in metres.
    u_range, v_range
        The open coordinate box U.
    parameters
        Extra names the expression strings may use (numbers).
    name
        For messages.

    Raises
    ------
    ValueError
        If the ranges are empty or not finite, f does not give three components, or the
        coordinates are degenerate or not orthogonal at a checked point (the message names
        the point).
    """

    def __init__(
        self,
        f: Callable[[Any, Any], Sequence[Any]] | Sequence[str],
        u_range: Sequence[float],
        v_range: Sequence[float],
        parameters: dict[str, float] | None = None,
        name: str = "surface",
    ) -> None:
        self.name = name
        self.u_range = _check_range(u_range, f"{name}.u_range")
        self.v_range = _check_range(v_range, f"{name}.v_range")
        uv = ca.SX.sym("u", 2)
        components = self._components(f, uv[0], uv[1], parameters or {})
        self._build(uv, ca.vertcat(*components))
        self._check_coordinates()
        self._grids: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def _components(self, f: Any, u: Any, v: Any, parameters: dict[str, float]) -> list[Any]:
        if isinstance(f, str):
            raise ValueError(f"{self.name}.f: expected three expressions, got one string")
        if callable(f):
            components = list(f(u, v))
        else:
            texts = list(f)
            if len(texts) != 3 or not all(isinstance(t, str) for t in texts):
                raise ValueError(f"{self.name}.f: expected three expression strings (x, y, z)")
            names = {**parameters, "u": u, "v": v}
            components = [evaluate(text, names) for text in texts]
        if len(components) != 3:
            raise ValueError(f"{self.name}.f: expected 3 components, got {len(components)}")
        return [ca.SX(c) for c in components]

    def _build(self, uv: ca.SX, f: ca.SX) -> None:
        df = ca.jacobian(f, uv)
        f_u, f_v = df[:, 0], df[:, 1]
        n_u, n_v = ca.norm_2(f_u), ca.norm_2(f_v)
        x, y = f_u / n_u, f_v / n_v
        z = ca.cross(x, y)
        dz = ca.jacobian(z, uv)
        dx = ca.jacobian(x, uv)
        K = ca.mtimes(ca.horzcat(x, y).T, ca.horzcat(dz[:, 0] / n_u, dz[:, 1] / n_v))
        Q = ca.mtimes(y.T, ca.horzcat(dx[:, 0] / n_u, dx[:, 1] / n_v))
        M = ca.diag(ca.vertcat(n_u, n_v))
        frame = ca.vertcat(ca.horzcat(x, y, z, f), ca.horzcat(0, 0, 0, 1))
        cos_angle = ca.dot(f_u, f_v) / (n_u * n_v)
        self._geometry = ca.Function(
            "surface_geometry", [uv], [f, frame, K, Q, M], ["u"], ["f", "T", "K", "Q", "M"]
        )
        self._check = ca.Function("surface_check", [uv], [n_u, n_v, cos_angle])

    def _check_coordinates(self) -> None:
        grid = []
        for lo, hi in (self.u_range, self.v_range):
            pad = _CHECK_MARGIN * (hi - lo)
            grid.append(np.linspace(lo + pad, hi - pad, _CHECK_POINTS))
        points = np.array([[a, b] for a in grid[0] for b in grid[1]]).T
        n_u, n_v, cos_angle = (
            np.asarray(r.full()).ravel() for r in self._check.map(points.shape[1])(points)
        )
        for k in range(points.shape[1]):
            point = tuple(float(c) for c in points[:, k])
            if not (math.isfinite(n_u[k]) and math.isfinite(n_v[k])):
                raise ValueError(
                    f"{self.name}: f or its derivatives are not finite at (u, v) = {point}"
                )
            if min(n_u[k], n_v[k]) < DEGENERACY_TOL:
                raise ValueError(
                    f"{self.name}: degenerate coordinates at (u, v) = {point}: "
                    f"|f_u| = {n_u[k]:.3g}, |f_v| = {n_v[k]:.3g}, expected both > {DEGENERACY_TOL}"
                )
            if not math.isfinite(cos_angle[k]):
                raise ValueError(
                    f"{self.name}: f or its derivatives are not finite at (u, v) = {point}"
                )
            if abs(cos_angle[k]) > ORTHOGONALITY_TOL:
                raise ValueError(
                    f"{self.name}: coordinates not orthogonal (Definition 2) at (u, v) = "
                    f"{point}: f_u·f_v/(|f_u||f_v|) = {cos_angle[k]:.3g}, expected 0 "
                    f"(tolerance {ORTHOGONALITY_TOL})"
                )

    @cached_property
    def structure_key(self) -> str:
        """What the surface's kernels are built from (its geometry function, serialized): the
        key of their compiled libraries (``models.compiled.compile_cached``)."""
        return structure_digest(self._geometry.serialize())

    def _u(self, u: Any) -> Any:
        return as_column(u, 2, f"{self.name}: u")

    def contains(self, u: Any) -> bool:
        """True when the numeric point u lies in the open box U."""
        u = np.asarray(u, dtype=float)
        return bool(
            self.u_range[0] < u[0] < self.u_range[1] and self.v_range[0] < u[1] < self.v_range[1]
        )

    @numeric_or_symbolic
    def point(self, u: Any) -> Any:
        """f(u), the point in the body frame (m), shape (3,)."""
        return self._geometry(self._u(u))[0]

    @numeric_or_symbolic
    def gauss_frame(self, u: Any) -> Any:
        """The Gauss frame of eq. 12 as a 4x4 transformation (body frame -> contact frame)."""
        return self._geometry(self._u(u))[1]

    @numeric_or_symbolic
    def curvature(self, u: Any) -> Any:
        """K of eq. 20 (1/m), shape (2, 2)."""
        return self._geometry(self._u(u))[2]

    @numeric_or_symbolic
    def torsion(self, u: Any) -> Any:
        """Q of eq. 21 (1/m), shape (1, 2)."""
        return self._geometry(self._u(u))[3]

    @numeric_or_symbolic
    def metric(self, u: Any) -> Any:
        """M of eq. 22 (m per unit coordinate), shape (2, 2)."""
        return self._geometry(self._u(u))[4]

    @numeric_or_symbolic
    def geometry(self, u: Any) -> tuple[Any, Any, Any, Any, Any]:
        """(f, T, K, Q, M) at u in one evaluation of the surface, shapes as the methods above."""
        return tuple(self._geometry(self._u(u)))

    def patch_grid(self, patch: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Interior grid coordinates (N, 2), N = n², of a patch ((u0, u1), (v0, v1)) clipped to
        the surface's box (the whole box where they do not overlap), and their Gauss frames
        (N, 4, 4), in one vectorised evaluation; computed once per patch and n (read-only)."""
        (u0, u1), (v0, v1) = patch
        key = (float(u0), float(u1), float(v0), float(v1), int(n))
        found = self._grids.get(key)
        if found is not None:
            return found
        (su0, su1), (sv0, sv1) = self.u_range, self.v_range
        u0, u1 = (max(u0, su0), min(u1, su1)) if max(u0, su0) < min(u1, su1) else (su0, su1)
        v0, v1 = (max(v0, sv0), min(v1, sv1)) if max(v0, sv0) < min(v1, sv1) else (sv0, sv1)
        us, vs = np.linspace(u0, u1, n + 2)[1:-1], np.linspace(v0, v1, n + 2)[1:-1]
        coords = np.array([(u, v) for u in us for v in vs])
        frames = np.asarray(self._geometry.map(len(coords))(coords.T)[1].full())
        frames = frames.reshape(4, len(coords), 4).transpose(1, 0, 2).copy()
        coords.setflags(write=False)
        frames.setflags(write=False)
        self._grids[key] = (coords, frames)
        return coords, frames

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, U={self.u_range} x {self.v_range})"


class Sphere(ParametricSurface):
    """Sphere of radius ρ in latitude/longitude (Example 1, eqs. 13-14).

    f(u, v) = (ρ cos u cos v, -ρ cos u sin v, ρ sin u), U = (-π/2, π/2) × (-π, π).
    """

    def __init__(self, radius: float, name: str = "sphere") -> None:
        self.radius = rho = _check_positive(radius, f"{name}.radius")
        super().__init__(
            lambda u, v: (
                rho * ca.cos(u) * ca.cos(v),
                -rho * ca.cos(u) * ca.sin(v),
                rho * ca.sin(u),
            ),
            (-math.pi / 2, math.pi / 2),
            (-math.pi, math.pi),
            name=name,
        )


class Cylinder(ParametricSurface):
    """Lateral surface of a cylinder of radius r and height h, axis = body z (eq. 51).

    The printed eq. 51 is left-handed (correction 8); this is the right-handed form
    f(u, v) = (r cos(v/r), -r sin(v/r), u) on U = (-h/2, h/2) × (-π r, π r): u is the axial
    coordinate and v the arc length, both in metres. K = diag(0, 1/r), Q = 0, M = I (eq. 52).
    """

    def __init__(self, radius: float, height: float, name: str = "cylinder") -> None:
        self.radius = r = _check_positive(radius, f"{name}.radius")
        self.height = h = _check_positive(height, f"{name}.height")
        super().__init__(
            lambda u, v: (r * ca.cos(v / r), -r * ca.sin(v / r), u),
            (-h / 2, h / 2),
            (-math.pi * r, math.pi * r),
            name=name,
        )


class Plane(ParametricSurface):
    """The plane z = 0 of its body frame, facing +z: f(u, v) = (u, v, 0). K = Q = 0, M = I."""

    def __init__(
        self,
        u_range: Sequence[float] = (-1.0, 1.0),
        v_range: Sequence[float] = (-1.0, 1.0),
        name: str = "plane",
    ) -> None:
        super().__init__(lambda u, v: (u, v, 0 * u), u_range, v_range, name=name)


class Torus(ParametricSurface):
    """Torus with major radius R (axis = body z) and minor radius r < R.

    f(u, v) = ((R + r cos u) cos v, -(R + r cos u) sin v, r sin u) on U = (-π, π)²; u runs
    around the tube, v around the axis (right-handed like eq. 14).
    """

    def __init__(self, major_radius: float, minor_radius: float, name: str = "torus") -> None:
        self.major_radius = R = _check_positive(major_radius, f"{name}.major_radius")
        self.minor_radius = r = _check_positive(minor_radius, f"{name}.minor_radius")
        if not r < R:
            raise ValueError(f"{name}: expected minor_radius < major_radius, got {r} >= {R}")
        super().__init__(
            lambda u, v: (
                (R + r * ca.cos(u)) * ca.cos(v),
                -(R + r * ca.cos(u)) * ca.sin(v),
                r * ca.sin(u),
            ),
            (-math.pi, math.pi),
            (-math.pi, math.pi),
            name=name,
        )


class Ellipsoid(ParametricSurface):
    """Ellipsoid x²/a² + y²/b² + z²/c² = 1 in orthogonal coordinates.

    Latitude/longitude is not orthogonal on a triaxial ellipsoid (docs/design.md), so:

    * a == b (a spheroid about body z, any c): latitude/longitude as eq. 14,
      f(u, v) = (a cos u cos v, -a cos u sin v, c sin u), U = (-π/2, π/2) × (-π, π);
    * a > b > c: lines-of-curvature (Jacobi ellipsoidal) coordinates, reparametrised by
      angles so that f is smooth: with k1 = (a²-b²)/(a²-c²), k2 = (b²-c²)/(a²-c²),
      f(p, q) = (a sin p √(k1 + k2 sin²q), b cos p sin q, c cos q √(1 - k1 sin²p))
      on U = (-π/2, π/2) × (-π, π). The four umbilics lie on the edge p = ±π/2.

    Other orderings are refused: rotate the body frame so that a ≥ b ≥ c, or a == b.
    """

    def __init__(self, a: float, b: float, c: float, name: str = "ellipsoid") -> None:
        self.axes = (
            _check_positive(a, f"{name}.a"),
            _check_positive(b, f"{name}.b"),
            _check_positive(c, f"{name}.c"),
        )
        a, b, c = self.axes
        if a == b:
            f = lambda u, v: (a * ca.cos(u) * ca.cos(v), -a * ca.cos(u) * ca.sin(v), c * ca.sin(u))  # noqa: E731
        elif a > b > c:
            k1 = (a * a - b * b) / (a * a - c * c)
            k2 = (b * b - c * c) / (a * a - c * c)
            f = lambda p, q: (  # noqa: E731
                a * ca.sin(p) * ca.sqrt(k1 + k2 * ca.sin(q) ** 2),
                b * ca.cos(p) * ca.sin(q),
                c * ca.cos(q) * ca.sqrt(1 - k1 * ca.sin(p) ** 2),
            )
        else:
            raise ValueError(
                f"{name}: expected semi-axes with a == b (spheroid) or a > b > c, got "
                f"({a}, {b}, {c}); rotate the body frame to order them"
            )
        super().__init__(f, (-math.pi / 2, math.pi / 2), (-math.pi, math.pi), name=name)
