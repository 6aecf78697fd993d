"""Surfaces (§2.3): Examples 1-2 (eqs. 15, 23), the cylinder's eq. 52, K/Q/M by differences."""

import math

import numpy as np
import pytest

from hyperjump.models.surface import Cylinder, Ellipsoid, ParametricSurface, Plane, Sphere, Torus
from tests.systems import helicoid

#: Finite-difference step for the geometric quantities, as a fraction of each coordinate
#: range, and the tolerance it supports (relative to the largest entry of K and Q).
FD_STEP = 1e-5
FD_RTOL = 1e-6

UV_POINTS = [(0.0, 0.0), (0.3, -0.7), (-1.2, 2.5), (1.4, -3.0)]


@pytest.mark.parametrize("rho", [1.0, 0.037])
@pytest.mark.parametrize(("u", "v"), UV_POINTS)
def test_example1_gauss_frame_eq15(rho, u, v):
    T = Sphere(rho).gauss_frame([u, v])
    su, cu, sv, cv = math.sin(u), math.cos(u), math.sin(v), math.cos(v)
    np.testing.assert_allclose(T[:3, 0], [-su * cv, su * sv, cu], atol=1e-15)
    np.testing.assert_allclose(T[:3, 1], [-sv, -cv, 0], atol=1e-15)
    np.testing.assert_allclose(T[:3, 2], [cu * cv, -cu * sv, su], atol=1e-15)
    np.testing.assert_allclose(T[:3, 3], rho * np.array([cu * cv, -cu * sv, su]), atol=1e-15)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


@pytest.mark.parametrize("rho", [1.0, 0.037])
@pytest.mark.parametrize(("u", "v"), UV_POINTS)
def test_example2_K_Q_M_eq23(rho, u, v):
    s = Sphere(rho)
    np.testing.assert_allclose(s.curvature([u, v]), np.eye(2) / rho, rtol=1e-13, atol=1e-13 / rho)
    np.testing.assert_allclose(
        s.torsion([u, v]), [[0, -math.tan(u) / rho]], rtol=1e-13, atol=1e-13 / rho
    )
    np.testing.assert_allclose(
        s.metric([u, v]), np.diag([rho, rho * math.cos(u)]), rtol=1e-13, atol=1e-15
    )


@pytest.mark.parametrize(("r", "h"), [(0.01, 0.1), (0.013, 0.05)])
def test_cylinder_eq52_and_outward_normal(r, h):
    c = Cylinder(r, h)
    for u, v in [(0.0, 0.0), (0.3 * h, 0.5 * r), (-0.4 * h, -2.9 * r)]:
        np.testing.assert_allclose(c.curvature([u, v]), np.diag([0, 1 / r]), atol=1e-12 / r)
        np.testing.assert_allclose(c.torsion([u, v]), np.zeros((1, 2)), atol=1e-12 / r)
        np.testing.assert_allclose(c.metric([u, v]), np.eye(2), atol=1e-15)
        T = c.gauss_frame([u, v])
        radial = np.array([T[0, 3], T[1, 3], 0]) / r
        np.testing.assert_allclose(T[:3, 2], radial, atol=1e-15)  # right-handed: z outward
    assert c.u_range == pytest.approx((-h / 2, h / 2))
    assert c.v_range == pytest.approx((-math.pi * r, math.pi * r))


def _numeric_geometry(surface, uv):
    """K, Q, M from central differences of f alone (an independent route to eqs. 12, 20-22)."""
    du = FD_STEP * (surface.u_range[1] - surface.u_range[0])
    dv = FD_STEP * (surface.v_range[1] - surface.v_range[0])
    eu, ev = np.array([du, 0]), np.array([0, dv])

    def frame(p):
        fu = (surface.point(p + eu) - surface.point(p - eu)) / (2 * du)
        fv = (surface.point(p + ev) - surface.point(p - ev)) / (2 * dv)
        x, y = fu / np.linalg.norm(fu), fv / np.linalg.norm(fv)
        return x, y, np.cross(x, y), np.linalg.norm(fu), np.linalg.norm(fv)

    x, y, _, nu, nv = frame(uv)
    dz = [(frame(uv + e)[2] - frame(uv - e)[2]) / (2 * d) for e, d in ((eu, du), (ev, dv))]
    dx = [(frame(uv + e)[0] - frame(uv - e)[0]) / (2 * d) for e, d in ((eu, du), (ev, dv))]
    K = np.array([[x @ dz[0] / nu, x @ dz[1] / nv], [y @ dz[0] / nu, y @ dz[1] / nv]])
    Q = np.array([[y @ dx[0] / nu, y @ dx[1] / nv]])
    return K, Q, np.diag([nu, nv])


SURFACES = [
    Sphere(0.05),
    Cylinder(0.01, 0.1),
    Torus(0.1, 0.03),
    Ellipsoid(0.05, 0.05, 0.02),
    Ellipsoid(0.06, 0.04, 0.025),
    helicoid(),
]


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: repr(s))
def test_K_Q_M_against_finite_differences_of_f(surface):
    rng = np.random.default_rng(7)
    (u0, u1), (v0, v1) = surface.u_range, surface.v_range
    for _ in range(4):
        uv = np.array(
            [
                rng.uniform(u0 + 0.1 * (u1 - u0), u1 - 0.1 * (u1 - u0)),
                rng.uniform(v0 + 0.1 * (v1 - v0), v1 - 0.1 * (v1 - v0)),
            ]
        )
        K, Q, M = _numeric_geometry(surface, uv)
        scale = max(np.abs(K).max(), np.abs(Q).max())
        np.testing.assert_allclose(surface.curvature(uv), K, atol=FD_RTOL * scale)
        np.testing.assert_allclose(surface.torsion(uv), Q, atol=FD_RTOL * scale)
        np.testing.assert_allclose(surface.metric(uv), M, rtol=FD_RTOL)


def test_helicoid_has_nondiagonal_K_and_nonzero_Q():
    h = helicoid()
    K, Q = h.curvature([0.1, 0.3]), h.torsion([0.1, 0.3])
    assert abs(K[0, 1]) > 1.0
    assert abs(K[0, 0]) < 1e-12
    assert abs(Q[0, 1]) > 1.0


@pytest.mark.parametrize("axes", [(0.06, 0.04, 0.025), (0.05, 0.05, 0.02), (0.03, 0.03, 0.07)])
def test_ellipsoid_points_lie_on_it_and_normals_point_out(axes):
    e = Ellipsoid(*axes)
    a, b, c = axes
    rng = np.random.default_rng(11)
    for _ in range(20):
        uv = [rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1)]
        T = e.gauss_frame(uv)
        p = T[:3, 3]
        assert (p[0] / a) ** 2 + (p[1] / b) ** 2 + (p[2] / c) ** 2 == pytest.approx(1, abs=1e-13)
        gradient = np.array([p[0] / a**2, p[1] / b**2, p[2] / c**2])
        np.testing.assert_allclose(T[:3, 2], gradient / np.linalg.norm(gradient), atol=1e-12)


def test_torus_normal_points_away_from_the_tube_centre():
    t = Torus(0.1, 0.03)
    for u, v in [(0.0, 0.0), (2.0, 1.0), (-2.5, -2.0)]:
        T = t.gauss_frame([u, v])
        centre = 0.1 * np.array([math.cos(v), -math.sin(v), 0])
        np.testing.assert_allclose(T[:3, 2], (T[:3, 3] - centre) / 0.03, atol=1e-13)


def test_plane_and_expression_surface_agree():
    """Two routes to one surface: a callable and the same map as expression strings."""
    with pytest.raises(ValueError, match="not orthogonal"):  # a saddle z = k u v: f_u·f_v = k² u v
        ParametricSurface(["u", "v", "k*u*v"], (-0.1, 0.1), (0.05, 0.1), parameters={"k": 3.0})
    p = Plane((-0.2, 0.2), (-0.1, 0.3))
    q = ParametricSurface(["u", "v", "0"], (-0.2, 0.2), (-0.1, 0.3))
    for uv in [(0.0, 0.0), (0.1, 0.2)]:
        np.testing.assert_allclose(p.gauss_frame(uv), q.gauss_frame(uv))
        np.testing.assert_allclose(p.curvature(uv), np.zeros((2, 2)))


def test_non_orthogonal_and_degenerate_parametrisations_name_the_point():
    with pytest.raises(ValueError, match=r"not orthogonal \(Definition 2\) at \(u, v\) = \("):
        ParametricSurface(["u", "u + v", "0"], (0, 1), (0, 1))
    with pytest.raises(ValueError, match="degenerate coordinates at"):
        ParametricSurface(["u", "0*v", "0"], (0, 1), (0, 1))
    with pytest.raises(ValueError, match="not finite"):
        ParametricSurface(["u", "v", "sqrt(u)"], (-1, 1), (0, 1))


def test_bad_construction_input():
    with pytest.raises(ValueError, match="radius: expected a positive finite number, got -1"):
        Sphere(-1)
    with pytest.raises(ValueError, match="positive finite number, got nan"):
        Cylinder(float("nan"), 1.0)
    with pytest.raises(ValueError, match="expected min < max"):
        Plane((1.0, 1.0), (0.0, 1.0))
    with pytest.raises(ValueError, match="expected minor_radius < major_radius"):
        Torus(0.1, 0.2)
    with pytest.raises(ValueError, match="a == b \\(spheroid\\) or a > b > c"):
        Ellipsoid(0.02, 0.03, 0.04)
    with pytest.raises(ValueError, match="three expression strings"):
        ParametricSurface(["u", "v"], (0, 1), (0, 1))
    with pytest.raises(ValueError, match="unknown name 'w'"):
        ParametricSurface(["u", "v", "w"], (0, 1), (0, 1))
    with pytest.raises(ValueError, match=r"u: expected shape \(2,\)"):
        Sphere(1.0).gauss_frame([0.0, 1.0, 2.0])


def test_patch_grid_is_the_gauss_frames_clipped_to_the_box_and_computed_once():
    """Two routes to one result: the batched grid's frames are gauss_frame at each point; the
    patch is clipped to the surface's box; a second call returns the same read-only arrays."""
    cyl = Cylinder(0.01, 0.1)
    coords, frames = cyl.patch_grid(((-0.02, 0.02), (-math.inf, math.inf)), 5)
    assert coords.shape == (25, 2)
    assert frames.shape == (25, 4, 4)
    for (u, v), frame in zip(coords, frames, strict=True):
        np.testing.assert_allclose(frame, cyl.gauss_frame([u, v]), rtol=0, atol=1e-15)
    v0, v1 = cyl.v_range
    assert coords[:, 0].min() > -0.02
    assert coords[:, 0].max() < 0.02
    assert v0 < coords[:, 1].min()
    assert coords[:, 1].max() < v1
    again = cyl.patch_grid(((-0.02, 0.02), (-math.inf, math.inf)), 5)
    assert again[0] is coords
    assert again[1] is frames
    with pytest.raises(ValueError, match="read-only"):
        frames[0, 0, 0] = 1.0
