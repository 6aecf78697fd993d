"""Collision meshes generated from surfaces (models/surface_mesh.py, ``collision: surface``)."""

from __future__ import annotations

import math

import fcl
import numpy as np
import pytest

from hyperjump.models.geometry import CollisionScene, Sphere
from hyperjump.models.surface import Cylinder, Ellipsoid, ParametricSurface, Plane, Torus
from hyperjump.models.surface import Sphere as SphereSurface
from hyperjump.models.surface_mesh import surface_mesh, surface_shape

ELLIPSOID = (0.04, 0.03, 0.02)
TORUS = (0.05, 0.01)


def _closed_surfaces():
    a, b, c = ELLIPSOID
    return [
        ("sphere", SphereSurface(0.03), 4 / 3 * math.pi * 0.03**3, True),
        ("spheroid", Ellipsoid(0.03, 0.03, 0.02), 4 / 3 * math.pi * 0.03 * 0.03 * 0.02, True),
        ("triaxial", Ellipsoid(a, b, c), 4 / 3 * math.pi * a * b * c, True),
        ("torus", Torus(*TORUS), 2 * math.pi**2 * TORUS[0] * TORUS[1] ** 2, False),
    ]


@pytest.mark.parametrize(("name", "surface", "volume", "convex"), _closed_surfaces())
def test_closed_surfaces_give_closed_inscribed_meshes(name, surface, volume, convex):
    """Seams, poles and the triaxial ellipsoid's folded edge are merged: the mesh is closed,
    its vertices lie on the surface, its volume approaches the body's from below."""
    volumes = []
    for resolution in (16, 32, 64):
        mesh = surface_mesh(surface, resolution)
        assert mesh.is_watertight, (name, resolution)
        assert mesh.volume > 0  # outward orientation
        volumes.append(mesh.volume)
    assert volumes[0] < volumes[1] < volumes[2] < volume
    assert volume - volumes[2] < 0.3 * (volume - volumes[1])  # second order in the grid step
    assert volumes[2] == pytest.approx(volume, rel=5e-3)
    shape = surface_shape(surface, 32)
    assert shape.is_mesh is not convex  # convex: fcl.Convex; the torus: a BVH
    assert isinstance(shape.make_geometry(), fcl.Convex if convex else fcl.BVHModel)


def test_vertices_lie_on_the_surface():
    a, b, c = ELLIPSOID
    mesh = surface_mesh(Ellipsoid(a, b, c), 24)
    x, y, z = np.asarray(mesh.vertices).T
    np.testing.assert_allclose((x / a) ** 2 + (y / b) ** 2 + (z / c) ** 2, 1.0, atol=1e-12)
    R, r = TORUS
    x, y, z = np.asarray(surface_mesh(Torus(R, r), 24).vertices).T
    np.testing.assert_allclose((np.hypot(x, y) - R) ** 2 + z**2, r**2, atol=1e-15)


@pytest.mark.slow
def test_distance_to_a_generated_ellipsoid_within_the_sagitta():
    """A probe sphere off each axis of the triaxial ellipsoid: the convex mesh's distance
    (exact for fcl.Convex) is the true gap plus at most the mesh's shortfall."""
    a, b, c = ELLIPSOID
    shape = surface_shape(Ellipsoid(a, b, c), 64)
    sagitta = a * (1 - math.cos(math.pi / 64)) * 4  # the grid's worst cell on this ellipsoid
    for axis, semi in zip(np.eye(3), ELLIPSOID, strict=True):
        for sign in (1, -1):
            scene = CollisionScene()
            scene.add_body("ellipsoid", [shape])
            T = np.eye(4)
            T[:3, 3] = sign * axis * (semi + 0.01 + 0.005)
            scene.add_body("probe", [Sphere(0.005, T_BS=T)])
            d = scene.distance("ellipsoid", "probe").distance
            assert 0.01 - 1e-12 <= d <= 0.01 + sagitta


def test_open_patches():
    """A convex open patch (a dome, a cylinder's side) bounds a convex solid; a flat patch
    stays a triangle mesh."""
    dome = ParametricSurface(
        ("0.02*cos(u)*cos(v)", "-0.02*cos(u)*sin(v)", "0.02*sin(u)"), (0.3, 1.5), (-1.0, 1.0)
    )
    for surface in (dome, Cylinder(0.01, 0.05)):
        shape = surface_shape(surface, 16)
        assert not shape.is_mesh
        assert not surface_mesh(surface, 16).is_watertight
    flat = surface_shape(Plane((-0.01, 0.01), (-0.02, 0.02)), 8)
    assert flat.is_mesh
    assert isinstance(flat.make_geometry(), fcl.BVHModel)


@pytest.mark.parametrize("resolution", [2, 2.5, True, -1])
def test_bad_resolution(resolution):
    with pytest.raises(ValueError, match="resolution"):
        surface_mesh(SphereSurface(0.01), resolution)
