"""Collision meshes generated from surfaces (``collision: surface`` in a task file).

A surface (f, U) of ``models.surface`` is sampled on a regular grid of its coordinate box
(``resolution`` intervals along each coordinate, the box's edges included) and triangulated.
Grid points that coincide (a periodic coordinate's seam, a pole where a whole edge of the box
maps to one point, a fold such as the edge of the triaxial ellipsoid's coordinates) are
merged and the triangles that collapse are dropped, so that a closed surface (sphere,
ellipsoid, torus, a closed parametric surface) gives a closed mesh.

Every vertex lies on the surface, so the mesh is *inscribed*: for a convex surface its solid
lies inside the true body (a fingertip on the object stays within the intended-contact
tolerance of touching) and falls short of it by at most the sagitta of a grid cell, about
``r (1 - cos(π / resolution))`` for a sphere of radius r spanned by 2π in one coordinate
(0.5 % of r at the default resolution 32).

The shape is a convex solid where it can be (``fcl.Convex``, exact signed distance): the
hull of the vertices when every vertex lies on it, for a closed surface (a sphere, an
ellipsoid) as for an open patch (a dome, a cylinder's lateral surface: the patch and the
flat faces that close it bound a convex solid). Anything else (a torus, a saddle, a
flat patch) stays a triangle mesh (``fcl.BVHModel``); an open one detects crossings, not
containment.
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

import numpy as np

from hyperjump.models.geometry import Mesh
from hyperjump.models.surface import ParametricSurface
from hyperjump.models.tolerances import MESH_FLAT_RTOL, MESH_HULL_RTOL, MESH_MERGE_RTOL

if TYPE_CHECKING:  # trimesh takes about a second to import: only a generated mesh needs it
    import trimesh

log = logging.getLogger(__name__)

#: Grid intervals along each surface coordinate when none is given (count).
DEFAULT_RESOLUTION = 32

#: The fewest grid intervals per coordinate (count): fewer cannot close a sphere.
MIN_RESOLUTION = 3


def _grid(surface: ParametricSurface, resolution: int) -> np.ndarray:
    """Points f(u, v) (resolution + 1, resolution + 1, 3) on the closed coordinate box."""
    (u0, u1), (v0, v1) = surface.u_range, surface.v_range
    us, vs = np.linspace(u0, u1, resolution + 1), np.linspace(v0, v1, resolution + 1)
    uv = np.array([(u, v) for u in us for v in vs]).T
    points = np.asarray(surface._geometry.map(uv.shape[1])(uv)[0].full()).T
    return points.reshape(resolution + 1, resolution + 1, 3)


def _merge(vertices: np.ndarray, faces: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Merge vertices closer than ``tol`` (m); drop the faces that collapse or repeat."""
    from scipy.spatial import cKDTree

    parent = np.arange(len(vertices))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i, j in cKDTree(vertices).query_pairs(tol):
        ri, rj = root(i), root(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)
    roots = np.array([root(i) for i in range(len(vertices))])
    keep, new_index = np.unique(roots, return_inverse=True)
    faces = new_index[faces]
    distinct = (
        (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
    )
    faces = faces[distinct]
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    return vertices[keep], faces[np.sort(first)]


def surface_mesh(
    surface: ParametricSurface, resolution: int = DEFAULT_RESOLUTION
) -> trimesh.Trimesh:
    """The inscribed triangle mesh of a surface, in its body frame (m).

    Parameters
    ----------
    surface
        The surface; its whole coordinate box is meshed.
    resolution
        Grid intervals along each coordinate (an integer >= ``MIN_RESOLUTION``).

    Returns
    -------
    trimesh.Trimesh
        Vertices on the surface (m), faces oriented as the surface (f_u × f_v, outwards);
        closed (watertight) when the surface is.

    Raises
    ------
    ValueError
        For a resolution below the minimum, or a surface whose points are not finite or have
        no extent.
    """
    if (
        isinstance(resolution, bool)
        or not isinstance(resolution, int | np.integer)
        or resolution < MIN_RESOLUTION
    ):
        raise ValueError(
            f"expected a resolution (an integer) >= {MIN_RESOLUTION}, got {resolution!r}"
        )
    import trimesh

    n = int(resolution)
    points = _grid(surface, n)
    if not np.isfinite(points).all():
        raise ValueError(f"{surface.name}: the surface is not finite on its coordinate box")
    vertices = points.reshape(-1, 3)
    size = float(np.ptp(vertices, axis=0).max())
    if not size > 0:
        raise ValueError(f"{surface.name}: the surface has no extent")
    index = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    # (u, v) -> (u + du, v) -> (u + du, v + dv): counterclockwise about f_u × f_v
    faces = np.vstack([np.c_[a, b, c], np.c_[a, c, d]])
    vertices, faces = _merge(vertices, faces, MESH_MERGE_RTOL * size)
    triangles = vertices[faces]
    area = np.linalg.norm(
        np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1
    )
    faces = faces[area > (MESH_MERGE_RTOL * size) ** 2]
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.remove_unreferenced_vertices()
    return mesh


def _convex_hull(mesh: trimesh.Trimesh) -> trimesh.Trimesh | None:
    """The hull of the vertices when every vertex lies on it; None when one does not, or
    when the vertices are flat."""
    import trimesh

    vertices = np.asarray(mesh.vertices)
    size = float(np.ptp(vertices, axis=0).max())
    spread = np.linalg.svd(vertices - vertices.mean(axis=0), compute_uv=False)
    if spread[-1] <= MESH_FLAT_RTOL * size * np.sqrt(len(vertices)):
        return None  # a flat patch bounds no solid
    try:
        hull = trimesh.convex.convex_hull(vertices)
    except Exception as error:  # qhull refuses degenerate point sets
        log.debug("no convex hull: %s", error)
        return None
    if hull.volume <= MESH_FLAT_RTOL * size**3:
        return None
    normals = hull.face_normals
    offsets = np.einsum("ij,ij->i", normals, hull.triangles[:, 0])
    distance = (vertices @ normals.T - offsets).max(axis=1)  # 0 on the hull, < 0 inside
    if np.abs(distance).max() > MESH_HULL_RTOL * size:
        return None
    return hull


def surface_shape(
    surface: ParametricSurface,
    resolution: int = DEFAULT_RESOLUTION,
    T_BS: np.ndarray | None = None,
) -> Mesh:
    """A collision shape generated from a surface: the inscribed mesh of ``surface_mesh``,
    a convex solid where it is convex (see the module docstring), else a triangle mesh.

    Parameters
    ----------
    surface, resolution
        As ``surface_mesh``.
    T_BS : shape (4, 4), optional
        The shape's pose in its body frame (default the identity: the surface's own frame).
    """
    mesh = surface_mesh(surface, resolution)
    closed = bool(mesh.is_watertight)
    solid = _convex_hull(mesh)
    source = mesh if solid is None else solid
    kind = "convex" if solid is not None else ("closed mesh" if closed else "open mesh")
    log.debug(
        "%s: %s collision shape, %d vertices, %d faces",
        surface.name,
        kind,
        len(source.vertices),
        len(source.faces),
    )
    return Mesh(source, T_BS=np.eye(4) if T_BS is None else T_BS)
