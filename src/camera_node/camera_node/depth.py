"""A pinhole depth camera by ray casting (thesis 5.2.3: the wrist camera whose views ObjMod fuses).

Conventions (REP 103/118): the optical frame has z forward, x right, y down; a depth image holds,
per pixel, the distance along the optical axis (z, metres) of the first surface its ray meets, NaN
where it meets none within range. One ray per pixel centre, cast with Embree (imap_core.raycast).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from imap_core.raycast import Caster


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics without distortion: K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    @classmethod
    def from_fov(cls, width: int, height: int, fov_deg: float) -> "Intrinsics":
        """Square pixels, `fov_deg` the horizontal field of view, the principal point at the centre."""
        f = (width / 2.0) / np.tan(np.radians(fov_deg) / 2.0)
        return cls(int(width), int(height), f, f, (width - 1) / 2.0, (height - 1) / 2.0)

    @property
    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def rays(self) -> np.ndarray:
        """(H*W, 3) directions in the optical frame, row-major, with z = 1 (not unit)."""
        u, v = np.meshgrid(np.arange(self.width), np.arange(self.height))
        return np.column_stack([((u - self.cx) / self.fx).ravel(), ((v - self.cy) / self.fy).ravel(),
                                np.ones(u.size)])


@dataclass
class Render:
    """A rendered view: depth (H, W) along z, NaN for no return; the cosine of each return's incidence
    angle (between the ray and the surface normal, NaN for none); the face hit (-1 for none)."""

    depth: np.ndarray
    cos_incidence: np.ndarray
    faces: np.ndarray


def world_mesh(meshes) -> trimesh.Trimesh:
    """One mesh in the world frame from (vertices, faces, 4x4 pose) triples."""
    vs, fs, n = [], [], 0
    for v, f, pose in meshes:
        v = np.asarray(v, float).reshape(-1, 3)
        vs.append(v @ pose[:3, :3].T + pose[:3, 3])
        fs.append(np.asarray(f, np.int64).reshape(-1, 3) + n)
        n += len(v)
    if not vs:
        return trimesh.Trimesh()
    return trimesh.Trimesh(np.vstack(vs), np.vstack(fs), process=False)


def render(caster: Caster | None, camera_pose: np.ndarray, k: Intrinsics,
           near: float = 0.05, far: float = 5.0) -> Render:
    """The true depth image of the caster's mesh (world frame) seen from `camera_pose` (optical
    frame in the world, 4x4); `caster` None: an empty world (no returns)."""
    shape = (k.height, k.width)
    if caster is None:
        nan = np.full(shape, np.nan)
        return Render(nan, nan.copy(), np.full(shape, -1))
    d = k.rays()
    scale = np.linalg.norm(d, axis=1)                     # ray length per unit of depth
    directions = (d / scale[:, None]) @ camera_pose[:3, :3].T
    origins = np.broadcast_to(camera_pose[:3, 3], directions.shape)
    hit, _, faces, dist = caster.first(origins, directions)
    z = dist / scale
    ok = hit & (z >= near) & (z <= far)
    cos = np.abs(np.einsum("ij,ij->i", caster.normals[np.where(ok, faces, 0)], directions))
    return Render(np.where(ok, z, np.nan).reshape(shape), np.where(ok, cos, np.nan).reshape(shape),
                  np.where(ok, faces, -1).reshape(shape))


def points(depth: np.ndarray, k: Intrinsics, camera_pose: np.ndarray | None = None) -> np.ndarray:
    """(N, 3) points of the pixels with a depth, in the optical frame (or the world, given its pose)."""
    z = depth.ravel()
    ok = np.isfinite(z)
    p = k.rays()[ok] * z[ok, None]
    return p if camera_pose is None else p @ camera_pose[:3, :3].T + camera_pose[:3, 3]
