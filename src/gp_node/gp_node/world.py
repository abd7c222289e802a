"""The world gP plans in, read from ObjMod's poster (/objmod/objects) and a request's extra
obstacles: object meshes with their world poses, collision scenes built once per world state and
kept (with their path planners and PRM roadmaps) while the world does not change."""
from __future__ import annotations

import hashlib

import numpy as np

from imap_robots import mesh_msg
from imap_robots.scene import Scene

from .path_planning import PathPlanner


class WorldObject:
    def __init__(self, msg):
        self.msg, self.id, self.fixed = msg, msg.id, msg.fixed
        self.vertices, self.faces = mesh_msg.to_arrays(msg.mesh)
        self.pose = mesh_msg.pose_matrix(msg.pose)

    def world_vertices(self) -> np.ndarray:
        return self.vertices @ self.pose[:3, :3].T + self.pose[:3, 3]

    def key(self) -> bytes:
        return (self.id.encode() + np.ascontiguousarray(self.pose).tobytes() +
                np.float64(len(self.vertices)).tobytes() +
                np.ascontiguousarray(self.vertices[:16]).tobytes())


def objects(poster, extra=()) -> dict[str, WorldObject]:
    out = {}
    for k, m in enumerate(list(poster.objects if poster else []) + list(extra)):
        o = WorldObject(m)
        if len(o.vertices) and len(o.faces):
            out[o.id or f"obstacle{k}"] = o
    return out


def base_bounds(world: dict, *configs, margin: float = 1.5):
    """The square the base may roam: the world's objects and the given configurations, + margin."""
    pts = [o.world_vertices()[:, :2] for o in world.values()] + [np.asarray(q)[None, :2] for q in configs]
    pts = np.concatenate(pts)
    return tuple(pts.min(0) - margin), tuple(pts.max(0) + margin)


class Planners:
    """Path planners per (robot, world, held object, fingers): a scene and its roadmaps live as long
    as the world they were built for is the current one (a few are kept)."""

    def __init__(self, keep: int = 4):
        self.cache, self.keep = {}, keep

    def get(self, robot, world: dict, start, goal, holding: str = "", in_tool=None, fingers=None):
        obstacles = {k: o for k, o in world.items() if k != holding}
        h = hashlib.sha1(robot.end_effector.encode() + holding.encode())
        for k in sorted(obstacles):
            h.update(obstacles[k].key())
        if holding:
            h.update(np.ascontiguousarray(np.round(in_tool, 6)).tobytes())
        h.update(np.ascontiguousarray(np.round(fingers, 6)).tobytes())
        key = h.hexdigest()
        if key not in self.cache:
            attached = None
            if holding:
                held = world[holding]
                attached = (holding, held.vertices, held.faces, in_tool)
            scene = Scene(robot, [(k, o.vertices, o.faces, o.pose) for k, o in obstacles.items()],
                          attached=attached)
            if len(self.cache) >= self.keep:
                self.cache.pop(next(iter(self.cache)))
            self.cache[key] = PathPlanner(robot, scene, base_bounds(world, start, goal))
        return self.cache[key]
