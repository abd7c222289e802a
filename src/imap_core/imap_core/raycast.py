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
        """(hit mask, points, face ids, distances) of the first hit of each ray (unit directions).

        Embree is asked for the hit distances too (trimesh's intersects_first returns only the
        triangle), so the hit points cost one multiply-add."""
        origins = np.asarray(origins, float).reshape(-1, 3)
        directions = np.asarray(directions, float).reshape(-1, 3)
        wrap = self._embree._scene
        out = wrap.scene.run(((origins - wrap.origin) * wrap.scale).astype(np.float32),
                             directions.astype(np.float32), output=1)
        faces = np.asarray(out["primID"]).astype(np.int64)
        hit = faces >= 0
        dist = np.where(hit, np.asarray(out["tfar"], float) / wrap.scale, np.inf)
        points = np.where(hit[:, None], origins + np.where(hit, dist, 0.0)[:, None] * directions, np.nan)
        return hit, points, faces, dist
