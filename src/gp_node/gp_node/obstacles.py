"""The obstacles of a grasp plan, described once (thesis 3.4.2; pinocchio's rule applied to them:
the model once, scratch data per query).

An obstacle's geometry, in its own frame: its coal BVH (the hand's and the robot's coal checks),
its convex hull's face planes n . x <= d (hand_obstacles' vectorised verdicts), whether it is
convex, and its mesh for embree's point-in-mesh tests (planner.palm_clear). A query only places
them at the obstacle's pose. gP's world model builds one per object (id, revision) (world.py); a
plain call given arrays builds them for that call.
"""
from __future__ import annotations

import numpy as np
import trimesh

from imap_robots import collision


class ObstacleGeometry:
    def __init__(self, vertices, faces, bvh=None):
        """`bvh`: the mesh's coal BVH if it was built already."""
        self.mesh = trimesh.Trimesh(vertices, faces, process=False)
        self.convex = bool(self.mesh.is_convex)
        hull = self.mesh.convex_hull
        n = hull.face_normals
        d = np.einsum("ij,ij->i", n, hull.vertices[hull.faces[:, 0]])
        _, keep = np.unique(np.round(np.c_[n, d], 9), axis=0, return_index=True)  # coplanar triangles
        self.normals, self.offsets = n[keep], d[keep]
        self.centre = (hull.vertices.min(0) + hull.vertices.max(0)) / 2          # bounding sphere
        self.radius = float(np.linalg.norm(hull.vertices - self.centre, axis=1).max())
        self.bvh = collision.mesh_bvh(vertices, faces) if bvh is None else bvh

    def planes(self, pose) -> tuple[np.ndarray, np.ndarray]:
        """The hull's face planes at `pose` (4x4): normals (F, 3), offsets (F,) in the world."""
        pose = np.asarray(pose, float)
        n = self.normals @ pose[:3, :3].T
        return n, self.offsets + n @ pose[:3, 3]

    def sphere(self, pose) -> tuple[np.ndarray, float]:
        """The bounding sphere at `pose`: (centre in the world, radius)."""
        pose = np.asarray(pose, float)
        return pose[:3, :3] @ self.centre + pose[:3, 3], self.radius


def placed(obstacles) -> list[tuple[str, ObstacleGeometry, np.ndarray]]:
    """[(name, geometry, 4x4 pose)] of obstacles given as (name, vertices, faces, pose) (built
    here) or (name, ObstacleGeometry, None, pose) (built once by the caller: world.py)."""
    return [(name, v if f is None else ObstacleGeometry(v, f), np.asarray(pose, float))
            for name, v, f, pose in obstacles]
