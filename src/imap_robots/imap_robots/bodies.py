"""Another robot as obstacles: its collision geometry placed at a configuration, as convex meshes
(thesis 2.4: during a hand-over each robot is an obstacle of the other's motions).

Every collision shape of the robot is a primitive (urdf.py: boxes, cylinders, spheres); each is
given as the triangle mesh of that primitive (cylinders and spheres tessellated outside the true
surface, so the mesh contains the shape) in the obstacle form of imap_robots.scene.Scene and of
gP's grasp planner: (name, vertices, faces, 4x4 world pose).
"""
from __future__ import annotations

from functools import lru_cache

import coal
import numpy as np
import trimesh

from .collision import place_geometries

SECTIONS = 16   # facets of a cylinder's section


@lru_cache(maxsize=None)
def _primitive(kind: str, size: tuple) -> tuple[np.ndarray, np.ndarray]:
    """(vertices, faces) of a primitive in its own frame, containing it."""
    if kind == "box":
        m = trimesh.creation.box(2 * np.asarray(size))
    elif kind == "cylinder":
        r, half = size
        m = trimesh.creation.cylinder(r / np.cos(np.pi / SECTIONS), 2 * half, sections=SECTIONS)
    else:   # circumscribed: every facet plane at least the radius from the centre
        m = trimesh.creation.icosphere(subdivisions=1)
        m.vertices *= size[0] / np.einsum("fi,fi->f", m.triangles_center, m.face_normals).min()
        if kind == "capsule":   # the hull of the two end spheres
            m = trimesh.convex.convex_hull(np.concatenate([m.vertices + (0, 0, size[1]), m.vertices - (0, 0, size[1])]))
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def shape_mesh(geometry) -> tuple[np.ndarray, np.ndarray]:
    """The mesh of one coal primitive (Box, Cylinder, Sphere, Capsule: the human's, human.py)."""
    if isinstance(geometry, coal.Box):
        return _primitive("box", tuple(np.asarray(geometry.halfSide, float)))
    if isinstance(geometry, coal.Cylinder):
        return _primitive("cylinder", (float(geometry.radius), float(geometry.halfLength)))
    if isinstance(geometry, coal.Sphere):
        return _primitive("sphere", (float(geometry.radius),))
    if isinstance(geometry, coal.Capsule):
        return _primitive("capsule", (float(geometry.radius), float(geometry.halfLength)))
    raise TypeError(f"no mesh for a {type(geometry).__name__}")


def link_obstacles(robot, q, prefix: str) -> list:
    """The robot at configuration q as obstacles [(f"{prefix}:{geometry}", vertices, faces, pose)]."""
    data = robot.data()
    place_geometries(robot, q, data)
    out = []
    for i, g in enumerate(robot.geom.geometryObjects):
        v, f = shape_mesh(g.geometry)
        out.append((f"{prefix}:{g.name}", v, f, data.geom.oMg[i].homogeneous.copy()))
    return out
