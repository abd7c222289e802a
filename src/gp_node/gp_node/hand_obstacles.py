"""The hand against the obstacles, vectorised over the candidate grasps (thesis 3.4.2): the exact
verdict for most candidates before any coal query.

The hand's geometries are boxes and spheres (palm, finger plates, fingertips). An obstacle is
taken through the face planes n . x <= d of its convex hull:
  - free of it: one plane leaves a whole geometry outside (a separating plane: every box corner,
    or the sphere's centre farther than its radius);
  - colliding with it (convex obstacles only): a box corner or centre inside, a sphere's centre
    inside, or a sphere crossing the nearest plane at a point of the obstacle;
  - otherwise unknown: coal decides (reach.HandChecker.free).
A hand whose geometries' bounding spheres all miss the obstacle's, or all lie beyond one of its
planes, is free of it without the geometries' own tests (an obstacle across the room, or a wall
whose bounding sphere holds the room, costs one product).
"""
from __future__ import annotations

import coal
import numpy as np

from .obstacles import placed

TOL = 1e-9                                  # m: a contact closer than this is left to coal
CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)] + [[0, 0, 0]], float)
COLLIDES, UNKNOWN, FREE = -1, 0, 1


class ConvexObstacles:
    """The obstacles' hull face planes in the world (obstacles.placed: (name, vertices, faces,
    4x4 pose), or (name, ObstacleGeometry, None, pose) built once)."""

    def __init__(self, obstacles):
        self.planes = [(*g.planes(pose), g.convex, *g.sphere(pose)) for _, g, pose in placed(obstacles)]
        # (normals, offsets, convex, bounding sphere centre, radius)

    def states(self, shapes, poses: np.ndarray) -> np.ndarray:
        """(N,) COLLIDES, UNKNOWN or FREE of every obstacle, for hand geometries `shapes` (coal
        geometries) at world poses (N, G, 4, 4)."""
        out = np.full(len(poses), FREE)
        reach = np.array([_radius(shape) for shape in shapes])
        for normals, offsets, convex, centre, radius in self.planes:
            near = np.flatnonzero((np.linalg.norm(poses[:, :, :3, 3] - centre, axis=2) < reach + radius).any(1))
            near = near[~_separated(poses[near, :, :3, 3], reach, normals, offsets)]
            if not len(near):
                continue
            hit = np.zeros(len(near), bool)
            clear = np.ones(len(near), bool)
            for g, shape in enumerate(shapes):
                h, c = _geometry(shape, poses[near, g], normals, offsets)
                hit |= h & convex
                clear &= c
            mine = out[near]
            out[near] = np.where(hit, COLLIDES, np.where(clear | (mine == COLLIDES), mine, UNKNOWN))
        return out


def _separated(centres, radii, normals, offsets) -> np.ndarray:
    """(N,) one hull plane leaves every geometry's bounding sphere (`centres` (N, G, 3), `radii` (G,))
    outside: the whole hand is free of the hull (a wall's bounding sphere holds the room, its planes
    do not)."""
    if not np.isfinite(radii).all():
        return np.zeros(len(centres), bool)
    s = centres @ normals.T - offsets - radii[:, None]                  # (N, G, F)
    return (s.min(1) > TOL).any(1)


def _radius(shape) -> float:
    """The radius of a hand geometry's bounding sphere about its frame's origin (inf: unknown shape)."""
    if isinstance(shape, coal.Box):
        return float(np.linalg.norm(shape.halfSide))
    if isinstance(shape, coal.Sphere):
        return float(shape.radius)
    return np.inf


def _geometry(shape, pose, normals, offsets):
    """(colliding, free) of one hand geometry at poses (N, 4, 4) against one hull."""
    rot, t = pose[:, :3, :3], pose[:, :3, 3]
    if isinstance(shape, coal.Box):
        pts = np.einsum("nij,kj->nki", rot, CORNERS * shape.halfSide) + t[:, None]
        s = pts @ normals.T - offsets                                   # (N, 9, F)
        return (s < -TOL).all(2).any(1), (s.min(1) > TOL).any(1)
    if isinstance(shape, coal.Sphere):
        r = shape.radius
        s = t @ normals.T - offsets                                     # (N, F)
        near = s.argmax(1)
        foot = t - s[np.arange(len(t)), near, None] * normals[near]     # on the nearest plane
        on_face = (foot @ normals.T - offsets <= TOL).all(1)
        smax = s.max(1)
        return (smax < -TOL) | (on_face & (smax < r - TOL)), smax > r + TOL
    n = len(pose)
    return np.zeros(n, bool), np.zeros(n, bool)
