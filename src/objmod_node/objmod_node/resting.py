"""An object put on a support (a scene file's `on:`): its lowest point on one of the support's upward
surfaces under a point, as the thesis' initial state puts objects on the furniture (2.1.1)."""
from __future__ import annotations

import math

import numpy as np
import trimesh
from scipy.spatial.transform import Rotation


def support_heights(part, x: float, y: float) -> list[float]:
    """Heights of the part's upward faces above world (x, y), bottom first ([] if none)."""
    mesh = trimesh.Trimesh(part.vertices, part.faces, process=False)
    mesh.apply_transform(part.pose)
    top = float(mesh.bounds[1, 2]) + 1.0
    locs, _, tri = mesh.ray.intersects_location([[x, y, top]], [[0.0, 0.0, -1.0]], multiple_hits=True)
    if len(tri) == 0:
        return []
    z = np.sort(locs[mesh.face_normals[tri, 2] > 0.5, 2])
    return [float(h) for i, h in enumerate(z) if i == 0 or h - z[i - 1] > 1e-6]


def resting_pose(part_vertices, support, xy, yaw: float = 0.0, level: int = -1) -> np.ndarray:
    """Pose of an object put on `support` at xy (support frame) turned by yaw: its lowest point on
    the chosen upward surface. ValueError if there is no surface there."""
    s = support.pose
    x, y = (s @ [float(xy[0]), float(xy[1]), 0.0, 1.0])[:2]
    heights = support_heights(support, x, y)
    if not heights:
        raise ValueError(f"({xy[0]:g}, {xy[1]:g}) is not over {support.id!r}")
    if not -len(heights) <= level < len(heights):
        raise ValueError(f"{support.id!r} has {len(heights)} surface(s) there, no level {level}")
    rot = Rotation.from_euler("z", math.atan2(s[1, 0], s[0, 0]) + yaw).as_matrix()
    lowest = float((np.asarray(part_vertices, float) @ rot.T)[:, 2].min())
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = (x, y, heights[level] - lowest)
    return pose
