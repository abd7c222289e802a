"""OD_op: object decomposition (thesis 2.1.9, chapter 4), on closed triangle meshes.

- Inertial-axes decomposition (IAD, section 4.3, Alg. 12): the plane through the mass centre
  normal to an inertial axis cuts the object into two closed parts, the cross section triangulated
  into both (manifold3d's exact plane split). One pair per axis; applied again to a part, it
  decomposes recursively. The parts are not convex in general.
- Approximate convex decomposition (section 4.4): lambda-approximate convex components. The
  thesis' cut at the deepest notch [Lien 05] is not reproduced here: CoACD (Wei et al. 2022,
  concavity-aware cutting planes chosen by tree search) decomposes, its concavity threshold
  playing lambda's part; its components are the convex hulls of the parts.
- Concavity (section 4.4.1): how far the deepest notch lies below the convex hull's bridges,
  measured along the hull's normals from points sampled on it (0 for a convex object).
"""
from __future__ import annotations

import coacd
import manifold3d
import numpy as np
import trimesh

from imap_core.errors import NamedError
from imap_core.inertia import inertia

coacd.set_log_level("error")


class DecompositionError(NamedError):
    pass


def _manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    solid = manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32),
                                                tri_verts=np.asarray(mesh.faces, np.uint32)))
    if solid.status() != manifold3d.Error.NoError:
        raise DecompositionError("gp::not_watertight", f"the mesh is not a closed manifold ({solid.status()})")
    return solid


def _trimesh(solid: manifold3d.Manifold) -> trimesh.Trimesh:
    m = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(m.vert_properties[:, :3], float), np.asarray(m.tri_verts, np.int64))


def split(mesh: trimesh.Trimesh, normal, point) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """The parts of `mesh` on the positive and the negative side of the plane (normal, point),
    each closed by the cross section. Raises gp::no_partition when the plane misses the object."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    above, below = _manifold(mesh).split_by_plane(tuple(normal), float(normal @ np.asarray(point, float)))
    if above.is_empty() or below.is_empty():
        raise DecompositionError("gp::no_partition", "the cutting plane does not cross the object")
    return _trimesh(above), _trimesh(below)


def inertial_axes_pairs(mesh: trimesh.Trimesh) -> list[tuple[trimesh.Trimesh, trimesh.Trimesh]]:
    """Alg. 12: one pair of parts per inertial axis, cut through the mass centre normal to that
    axis; the axis of smallest moment (the object's length) first."""
    ia = inertia(mesh)
    return [split(mesh, ia.axes[:, k], ia.center) for k in range(3)]


def concavity(mesh: trimesh.Trimesh, samples: int = 20000, seed: int = 0) -> float:
    """Section 4.4.1: the length of the straight line from the deepest notch to the convex hull
    (m): from points sampled on the hull, along its inward normal, to the object's surface (0 where
    the hull lies on the surface; across the hull where the line misses the object, a hole)."""
    hull = mesh.convex_hull
    points, face = trimesh.sample.sample_surface(hull, samples, seed=seed)
    inward = -hull.face_normals[face]
    start = points - 1e-6 * inward
    depth = np.zeros(len(points))
    hit, ray, _ = mesh.ray.intersects_location(start, inward, multiple_hits=False)
    depth[ray] = np.linalg.norm(hit - points[ray], axis=1) * np.sign(np.einsum("ij,ij->i", hit - points[ray], inward[ray]))
    missed = np.setdiff1d(np.arange(len(points)), ray)
    if len(missed):
        out, ray_out, _ = hull.ray.intersects_location(points[missed] + 1e-6 * inward[missed], inward[missed],
                                                       multiple_hits=False)
        depth[missed[ray_out]] = np.linalg.norm(out - points[missed[ray_out]], axis=1)
    return float(max(depth.max(), 0.0))


def approximate_convex(mesh: trimesh.Trimesh, threshold: float = 0.05, max_parts: int = -1,
                       seed: int = 0) -> list[trimesh.Trimesh]:
    """Section 4.4: lambda-approximate convex components (CoACD's threshold, relative to the
    object's size), largest volume first; at most `max_parts` (merged) if given."""
    parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32)),
                            threshold=threshold, max_convex_hull=max_parts, seed=seed)
    meshes = [trimesh.Trimesh(v, f) for v, f in parts]
    return sorted(meshes, key=lambda m: -m.volume)
