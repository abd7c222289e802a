"""SP_op: stable placements of an object on a support surface (thesis 2.1.5).

An object at rest on a plane touches it with a face of its convex hull; the placement is stable
when the vertical through the mass centre meets that face: the mass centre's projection lies in
the support polygon. The stability margin is the distance from the projected mass centre to the
polygon's border. Beyond the thesis, a placement must also resist a small tilt (`MIN_TILT`: the
angle margin / height at which it would tip): the many tiny faces of a tessellated sphere each
contain their projected centre, yet the sphere rolls.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from imap_robots import collision

MIN_TILT = np.radians(10.0)   # rad: a placement tipping at a smaller tilt is not stable


@dataclass
class Placement:
    face: int                 # the hull facet (a group of coplanar hull triangles)
    rotation: np.ndarray      # 3x3 object -> world: the face's outward normal points down
    height: float             # of the mass centre above the face
    margin: float             # m, projected mass centre to the face polygon's border


def _rotation_down(n: np.ndarray) -> np.ndarray:
    """A rotation taking unit vector n to -z (the smallest one)."""
    target = np.array([0.0, 0.0, -1.0])
    v, c = np.cross(n, target), float(np.dot(n, target))
    if c < -1 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])   # n = +z: half turn about x
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1 + c)


def _polygon_margin(points2: np.ndarray, p: np.ndarray) -> float:
    """Signed distance from p to the border of the convex hull of points2 (> 0 inside)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points2)
    # hull.equations: n . x + d <= 0 inside, n unit
    return float(-(hull.equations[:, :2] @ p + hull.equations[:, 2]).max())


def stable_placements(mesh: trimesh.Trimesh, center: np.ndarray, min_tilt: float = MIN_TILT) -> list[Placement]:
    """The stable resting faces of `mesh` (object frame, mass centre `center`), largest margin first."""
    hull = mesh.convex_hull
    groups = [list(f) for f in hull.facets]
    grouped = set(np.concatenate(groups)) if groups else set()
    groups += [[k] for k in range(len(hull.faces)) if k not in grouped]
    out = []
    for face, tris in enumerate(groups):
        n = hull.face_normals[tris[0]]
        pts = hull.vertices[np.unique(hull.faces[tris])]
        height = float(np.dot(pts[0] - center, n))        # mass centre above the face plane
        R = _rotation_down(n)
        pts2, c2 = (pts @ R.T)[:, :2], (R @ center)[:2]
        if len(pts2) < 3 or height <= 0:
            continue
        margin = _polygon_margin(pts2, c2)
        if margin <= 0 or np.arctan2(margin, height) < min_tilt:
            continue
        out.append(Placement(face, R, height, margin))
    out.sort(key=lambda p: -p.margin)
    return out


def support_top(vertices_world: np.ndarray, tol: float = 1e-3):
    """The top surface of a support (world vertices): its height and (K, 2) polygon corners."""
    z = vertices_world[:, 2].max()
    return float(z), vertices_world[vertices_world[:, 2] > z - tol, :2]


def placement_pose(mesh, placement: Placement, top_z: float, xy, yaw: float = 0.0, clearance: float = 0.0,
                   center=None):
    """The object pose (4x4 world) resting on the plane z = top_z with its projected mass centre
    (`center`, object frame: the mesh's by default) at `xy`, rotated by `yaw` about the vertical."""
    c, s = np.cos(yaw), np.sin(yaw)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    R = Rz @ placement.rotation
    v = mesh.convex_hull.vertices @ R.T
    pose = np.eye(4)
    pose[:3, :3] = R
    com = R @ np.asarray(mesh.center_mass if center is None else center, float)
    pose[:3, 3] = (xy[0] - com[0], xy[1] - com[1], top_z - v[:, 2].min() + clearance)
    return pose


def inside_polygon(points2: np.ndarray, polygon2: np.ndarray, tol: float = 1e-9) -> bool:
    """Every point of points2 lies in the convex hull of polygon2."""
    from scipy.spatial import ConvexHull

    eq = ConvexHull(polygon2).equations
    return bool(((points2 @ eq[:, :2].T + eq[:, 2]) <= tol).all())


def free_placements(mesh, center, shape, support_vertices, xy=None, yaw: float = 0.0, obstacles=(),
                    count: int = 0, stable=None) -> list[tuple[Placement, np.ndarray]]:
    """SP_op: the stable placements (with their 4x4 world poses) of the object (`mesh`, mass
    centre `center`, coal geometry `shape`) on the support (world vertices) at `xy` (the support's
    middle by default), whose footprint lies on the support's top and which are free of
    `obstacles` [(coal geometry, coal transform)]; largest margin first, at most `count` (0: all).
    `stable`: the object's stable_placements, if known (placement_cache)."""
    top, polygon = support_top(support_vertices)
    xy = tuple(polygon.mean(0)) if xy is None else xy
    out = []
    for p in stable_placements(mesh, center) if stable is None else stable:
        pose = placement_pose(mesh, p, top, xy, yaw, center=center)
        hull = mesh.convex_hull.vertices @ pose[:3, :3].T + pose[:3, 3]
        foot = hull[hull[:, 2] < top + 1e-4, :2]
        if not inside_polygon(foot, polygon) or collision.collides_any(shape, collision.transform(pose), obstacles):
            continue
        out.append((p, pose))
        if count and len(out) >= count:
            break
    return out
