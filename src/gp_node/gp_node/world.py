"""gP's world model (pinocchio's rule applied to the world: describe once, scratch data per
query): ObjMod's objects converted, and their planning models, obstacle geometry (BVHs, hulls:
obstacles.py) and path-planning scenes built, once per (id, revision); a new poster only moves
them (a query places the geometry at the poster's pose). The objects and poses come from
/objmod/poses (no meshes), each mesh from /objmod/meshes by (id, revision), as flat arrays. ObjMod
checked the meshes and published their mass properties: gP takes both as they are. A request's
inline mesh or extra obstacles have no revision: their key is a digest of their arrays.
"""
from __future__ import annotations

import hashlib
from functools import cached_property

import numpy as np
import trimesh

from genom import convert
from imap_core.inertia import given
from imap_core.mesh_check import checked_mesh
from imap_robots import collision
from imap_robots.scene import Scene

from .obstacles import ObstacleGeometry
from .path_planning import PathPlanner
from .planner import ObjectModel

KEEP = 32   # planning models kept (of objects no longer in the world, or inline meshes)


def digest(vertices, faces) -> str:
    return hashlib.sha1(np.ascontiguousarray(vertices, float).tobytes() +
                        np.ascontiguousarray(faces, np.int64).tobytes()).hexdigest()


class WorldObject:
    """One object: its mesh arrays (object frame), described once; its pose from the last poster."""

    def __init__(self, msg, vertices=None, faces=None):
        self.id, self.fixed, self.revision = msg.id, msg.fixed, msg.revision
        if vertices is None:
            vertices, faces = convert.mesh_of(msg)
        self.vertices, self.faces = vertices, faces
        self.key = (self.id, self.revision) if self.revision else digest(vertices, faces)
        self.msg = msg
        self.geometry = None   # its ObstacleGeometry, built by WorldModel.obstacles when first needed
        self.place(msg)

    def place(self, msg, tools=None) -> None:
        """The pose (and, held, the pose in the tool frame) of a newer poster. A held object is placed
        at its leader's tool (`tools`: {robot instance: 4x4 tool pose} from gP's own robot states),
        not where ObjMod last wrote it: ObjMod follows the robot a poster later, and a request sent
        just after a motion ended would otherwise see it where it was during the motion."""
        self.msg, self.pose = msg, convert.pose_matrix(msg.pose)
        self.in_tool = convert.pose_matrix(msg.pose_in_tool) if msg.attached else None
        leader = msg.held_by[0] if msg.held_by else None
        if self.in_tool is not None and tools and leader in tools:
            self.pose = tools[leader] @ self.in_tool

    def world_vertices(self) -> np.ndarray:
        return self.vertices @ self.pose[:3, :3].T + self.pose[:3, 3]

    @cached_property
    def bvh(self):
        return collision.mesh_bvh(self.vertices, self.faces)

    @cached_property
    def solid(self):
        """Its collision geometry as an obstacle (a convex hull, or its BVH: collision.solid)."""
        return collision.solid(self.vertices, self.faces)

    def transform(self):
        return collision.transform(self.pose)

    def obstacle(self):
        return self.id, self.vertices, self.faces, self.pose


class WorldModel:
    """ObjMod's world as gP plans in it; `builds` counts the planning models built,
    `obstacle_builds` the obstacle geometries."""

    def __init__(self, keep_planners: int = 4, read=lambda name: None):
        self.read = read                # the module's input ports: "meshes" (/objmod/meshes)
        self._meshes = (None, {})       # the last meshes poster, by (id, revision)
        self.objects: dict[str, WorldObject] = {}
        self.models: dict = {}          # WorldObject.key or digest -> (ObjectModel, note)
        self.builds = self.obstacle_builds = 0
        self.planners = Planners(keep_planners)

    def meshes(self) -> dict:
        """{(id, revision): model with its mesh} of the last /objmod/meshes."""
        poster = self.read("meshes")
        if poster is not self._meshes[0]:
            self._meshes = (poster, {(m.id, m.revision): m for m in (poster.objects if poster else [])})
        return self._meshes[1]

    def _whole(self, m):
        """The poster's model `m` with its mesh: itself if it carries one, else from /objmod/meshes."""
        return m if convert.has_flat_mesh(m) or len(m.mesh.triangles) else self.meshes().get((m.id, m.revision))

    def known(self, poster) -> set[str]:
        """The ids of the poster's objects whose mesh gP has (a mesh poster may come after the poses)."""
        return {m.id for m in (poster.objects if poster else []) if self._whole(m) is not None}

    def update(self, poster, extra=(), tools=None) -> dict[str, WorldObject]:
        """The world of a request: the poster's objects (converted again only when their
        (id, revision) changed; those whose mesh has not come yet left out; a held one at its
        leader's tool in `tools`, WorldObject.place) and a request's extra obstacles (converted)."""
        current = {}
        for m in poster.objects if poster else []:
            o = self.objects.get(m.id)
            if o is None or not m.revision or o.revision != m.revision:
                whole = self._whole(m)
                if whole is None:
                    continue
                o = WorldObject(whole)
            o.place(m, tools)
            if len(o.vertices) and len(o.faces):
                current[o.id] = o
        self.objects = current
        return {**current, **self.extra(extra, len(current))}

    @staticmethod
    def extra(msgs, first: int = 0) -> dict[str, WorldObject]:
        """A request's objects (ObjectModel messages), converted; unnamed ones numbered."""
        out = {}
        for k, m in enumerate(msgs):
            o = WorldObject(m)
            if len(o.vertices) and len(o.faces):
                out[o.id or f"obstacle{first + k}"] = o
        return out

    def obstacles(self, world: dict, but: str = "") -> list:
        """The objects of `world` but `but` as the grasp planner's obstacles (name,
        ObstacleGeometry, None, 4x4 pose): each object's geometry built once (per (id, revision)
        for the poster's, per request for a request's extra obstacles), placed at its pose."""
        out = []
        for k, o in world.items():
            if k == but:
                continue
            if o.geometry is None:
                o.geometry = ObstacleGeometry(o.vertices, o.faces, o.bvh)
                self.obstacle_builds += 1
            out.append((k, o.geometry, None, o.pose))
        return out

    def model(self, o: WorldObject) -> tuple[ObjectModel, str]:
        """The planning model of an object of the poster: ObjMod's checked mesh and mass properties."""
        if o.key not in self.models:
            m = o.msg
            if not m.revision or m.mass <= 0:   # not ObjMod's (a request's obstacle): checked here
                return self.mesh_model(o.vertices, o.faces)
            mesh = trimesh.Trimesh(o.vertices, o.faces, process=False)
            c, axes = m.center_of_mass, np.array([[a.x, a.y, a.z] for a in m.principal_axes]).T
            props = given(o.vertices, mesh.volume, m.mass, (c.x, c.y, c.z), m.inertia, axes,
                          m.principal_moments)
            self._keep(o.key, ObjectModel.build(mesh, props, o.bvh), "")
        return self.models[o.key]

    def mesh_model(self, vertices, faces) -> tuple[ObjectModel, str]:
        """The planning model of a request's mesh: checked (MeshError), keyed by its digest."""
        key = digest(vertices, faces)
        if key not in self.models:
            mesh, note = checked_mesh(vertices, faces)
            self._keep(key, ObjectModel.build(mesh), note)
        return self.models[key]

    def _keep(self, key, model, note) -> None:
        self.builds += 1
        if len(self.models) >= KEEP:
            self.models.pop(next(iter(self.models)))
        self.models[key] = (model, note)


def base_bounds(world: dict, *configs, margin: float = 1.5):
    """The square the base may roam: the world's objects and the given configurations, + margin."""
    pts = [o.world_vertices()[:, :2] for o in world.values()] + [np.asarray(q)[None, :2] for q in configs]
    pts = np.concatenate(pts)
    return tuple(pts.min(0) - margin), tuple(pts.max(0) + margin)


class Planners:
    """Path planners per (robot, world, held object, fingers): a scene and its roadmaps live as long
    as the world they were built for is the current one (a few are kept). The world is its
    objects' keys and poses."""

    def __init__(self, keep: int = 4):
        self.cache, self.keep = {}, keep

    def get(self, robot, world: dict, start, goal, holding: str = "", in_tool=None, fingers=None):
        obstacles = {k: o for k, o in world.items() if k != holding}
        h = hashlib.sha1(robot.end_effector.encode() + holding.encode())
        for k in sorted(obstacles):
            h.update(repr((k, obstacles[k].key)).encode() + np.ascontiguousarray(obstacles[k].pose).tobytes())
        if holding:
            h.update(np.ascontiguousarray(np.round(in_tool, 6)).tobytes())
        h.update(np.ascontiguousarray(np.round(fingers, 6)).tobytes())
        key = h.hexdigest()
        if key not in self.cache:
            attached = None
            if holding:
                attached = (holding, world[holding].bvh, None, in_tool)
            scene = Scene(robot, [(k, o.solid, None, o.pose) for k, o in obstacles.items()], attached=attached)
            if len(self.cache) >= self.keep:
                self.cache.pop(next(iter(self.cache)))
            self.cache[key] = PathPlanner(robot, scene, base_bounds(world, start, goal))
        return self.cache[key]
