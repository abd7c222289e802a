"""First hits of rays on a mesh with Embree (trimesh's pyembree intersector, ~1 us per ray)."""
from __future__ import annotations

import numpy as np
import trimesh
from trimesh.ray.ray_pyembree import RayMeshIntersector


class Caster:
    """Ray caster bound to one mesh; the mesh's face normals give the outward surface normals."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.mesh = mesh
        self._embree = RayMeshIntersector(mesh)
        self.normals = np.asarray(mesh.face_normals)

    def first(self, origins, directions):
        """(hit mask, points, face ids, distances) of the first hit of each ray."""
        origins = np.asarray(origins, float).reshape(-1, 3)
        directions = np.asarray(directions, float).reshape(-1, 3)
        faces = self._embree.intersects_first(origins, directions)
        hit = faces >= 0
        points = np.full(origins.shape, np.nan)
        dist = np.full(len(origins), np.inf)
        if hit.any():
            # the hit point on the hit triangle's plane along each ray (exact for a triangle)
            f = faces[hit]
            v0 = self.mesh.vertices[self.mesh.faces[f, 0]]
            n = self.normals[f]
            d = directions[hit]
            t = np.einsum("ij,ij->i", v0 - origins[hit], n) / np.einsum("ij,ij->i", d, n)
            dist[hit] = t
            points[hit] = origins[hit] + t[:, None] * d
        return hit, points, faces, dist
