"""Mesh files read for a task: bounded in size, one line of error for anything unreadable."""

from __future__ import annotations

import io
from pathlib import Path
from typing import TYPE_CHECKING

from hyperjump.models.display import cut, printable
from hyperjump.models.signals import deferred_signals
from hyperjump.problems.files import read_limited

if TYPE_CHECKING:  # trimesh takes about a second to import
    import trimesh

#: Largest mesh file read (bytes).
MAX_MESH_BYTES = 64_000_000

#: Mesh file types read (by the file's extension): single-file formats only.
MESH_TYPES = ("stl", "obj", "off", "ply", "glb")


def load_mesh(path: str | Path) -> trimesh.Trimesh:
    """A triangle mesh from a mesh file (``_read_mesh``), Ctrl-C held while trimesh reads it
    (it catches ``BaseException`` in places: ``models.signals``)."""
    with deferred_signals():
        return _read_mesh(Path(path))


def _read_mesh(path: Path) -> trimesh.Trimesh:
    """A triangle mesh from a file of one of ``MESH_TYPES`` (at most ``MAX_MESH_BYTES``);
    ValueError, one line, for anything else (the file is not a mesh, a face index is out of
    range, trimesh lacks an optional module)."""
    import trimesh

    where = printable(str(path))
    kind = path.suffix.lower().lstrip(".")
    if kind not in MESH_TYPES:
        raise ValueError(
            f"{where}: expected a mesh file ({', '.join('.' + t for t in MESH_TYPES)}), "
            f"got {cut(printable(path.suffix), 20) or 'no extension'}"
        )
    try:
        data = read_limited(path, MAX_MESH_BYTES)
    except OSError as error:
        raise ValueError(f"{where}: cannot read the mesh: {error.strerror or error}") from None
    except ValueError as error:
        raise ValueError(f"{where}: cannot read the mesh: {error}") from None
    try:
        loaded = trimesh.load(io.BytesIO(data), file_type=kind, force="mesh")
    except Exception as error:  # trimesh's loaders raise anything for a file that is not a mesh
        reason = cut(printable(str(error).split("\n")[0]), 120) or type(error).__name__
        raise ValueError(f"{where}: not a readable {kind} mesh: {reason}") from None
    if not isinstance(loaded, trimesh.Trimesh):
        raise ValueError(f"{where}: expected a triangle mesh, got {type(loaded).__name__}")
    return loaded
