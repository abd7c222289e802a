"""Input meshes are checked before any planning: empty, NaN, degenerate, non-watertight.

A mesh that is not watertight is repaired when trimesh can (merging duplicate vertices, fixing
winding and normals, filling small holes); the reply then says it was repaired. A scanned mesh
left with a few defective edges (at most 0.1%, or 12, as some YCB models) is accepted with a note: its
volume integrals are then approximate. Anything more open, or without volume, is refused: mass
properties (thesis 3.2.2) need a closed surface.
"""
from __future__ import annotations

import numpy as np
import trimesh

from .errors import NamedError

MAX_DEFECTS = 1e-3  # fraction of edges that may stay open (a few seams of a scanned mesh)
MIN_DEFECTS = 12    # ... or this many, whatever the mesh size
MAX_COORDINATE = 1e3  # m from its frame: any object or piece of furniture (the volume integrals stay finite)


class MeshError(NamedError):
    """The mesh cannot be used; `name` is the exception the request replies with (gP's names:
    ObjMod renames them)."""


def checked_mesh(vertices, faces) -> tuple[trimesh.Trimesh, str]:
    """A closed, consistently oriented trimesh, and a note of the repairs made ('' if none)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(v) == 0 or len(f) == 0:
        raise MeshError("genom::bad_input", f"empty mesh ({len(v)} vertices, {len(f)} triangles)")
    if not np.all(np.isfinite(v)):
        raise MeshError("genom::bad_input", "mesh vertices hold NaN or infinity")
    if np.abs(v).max() > MAX_COORDINATE:   # finite, but their volume integrals overflow (inf, then LinAlgError)
        raise MeshError("genom::bad_input", f"mesh vertices beyond {MAX_COORDINATE:g} m of its frame "
                        f"({np.abs(v).max():.3g} m)")
    if f.min() < 0 or f.max() >= len(v):
        raise MeshError("genom::bad_input", f"triangles index vertices outside 0..{len(v) - 1}")
    mesh = trimesh.Trimesh(v, f, process=True)   # not validate: dropping degenerate triangles opens a closed mesh
    notes = []
    if len(mesh.faces) < 4 or mesh.area <= 0:
        raise MeshError("gp::degenerate_mesh", "the mesh has no area (all triangles degenerate)")
    if not mesh.is_watertight:
        mesh.merge_vertices(digits_vertex=6)       # seams of coincident but separate vertices
        trimesh.repair.fill_holes(mesh)
        trimesh.repair.fix_normals(mesh)
        if mesh.is_watertight:
            notes.append("repaired: holes filled to make the mesh watertight")
        else:
            bad = defective_edges(mesh)
            if bad > max(MAX_DEFECTS * len(mesh.edges_unique), MIN_DEFECTS):
                raise MeshError("gp::not_watertight", f"the mesh has {bad} open or non-manifold "
                                f"edges of {len(mesh.edges_unique)} and could not be repaired")
            notes.append(f"repaired partly: {bad} open or non-manifold edges of "
                         f"{len(mesh.edges_unique)} remain; mass properties are approximate")
    if not mesh.is_winding_consistent:
        trimesh.repair.fix_winding(mesh)
        notes.append("repaired: triangle winding made consistent")
    if mesh.volume < 0:
        mesh.invert()
        notes.append("repaired: normals flipped outward")
    if mesh.volume <= 1e-12:
        raise MeshError("gp::degenerate_mesh", f"the mesh encloses no volume ({mesh.volume:.3g} m^3)")
    return mesh, "; ".join(notes)


def defective_edges(mesh: trimesh.Trimesh) -> int:
    """The edges not shared by exactly two triangles (open: 1, non-manifold: 3 or more)."""
    _, counts = np.unique(trimesh.grouping.hashable_rows(mesh.edges_sorted), return_counts=True)
    return int((counts != 2).sum())
