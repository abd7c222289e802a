"""Scene files: the world ObjMod starts from (thesis 2.1.1: "the initial state: the initial
location of the object and robots"), as YAML. No ROS here: gP's benchmarks and tests call it.

    robot: {end_effector: gripper3, base: [x, y, theta], arm: [j1, ..., j6]}   # arm optional
    robots: {qarm2: {...}}       # more robots by instance (as robot); human: {pose: [x, y, theta]}
    fixed:                       # furniture: obstacles, never grasped
      - id: table
        box: [sx, sy, sz]        # or source: a mesh file (relative to this file) / ycb:<name>,
        xyz: [x, y, z]           #   or boxes: [{box: [..], xyz: [..]}, ...] (one part, a union)
        rpy: [r, p, y]           # or yaw: y (radians); pose of the box centre / mesh frame
        support: true            # its upward faces are support surfaces
    objects:
      - id: mug
        source: ycb:025_mug      # or box: [sx, sy, sz]; optional scale, density (kg/m^3)
        on: table                # rest it on a support: its lowest point on the support's top
        xy: [dx, dy]             #   at dx, dy from the support's frame origin, in its frame
        yaw: 0.0                 #   turned by yaw about the vertical
        level: -1                #   which upward surface under it, bottom = 0 (default top)
      - id: cube
        box: [0.06, 0.06, 0.06]
        xyz: [1.0, 0.0, 0.75]    # or a free pose: xyz + rpy
    unseen:                      # objects of the simulated world that nobody has modelled: only the
      - id: can                  #   camera sees them (ObjMod's /objmod/unseen poster), until
        source: ycb:005_tomato_soup_can   # /objmod/model_from_views builds their model
        on: table
        xy: [0.1, 0.0]

Every mesh is loaded (YCB objects, files) so that resting heights are exact; the meshes are as
read (ObjMod checks them and computes their mass properties when it loads the scene). Ids, sizes,
poses and meshes are held to ObjMod's limits (limits.py); a scene file is at most MAX_BYTES.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field

import numpy as np
import trimesh
import yaml
from scipy.spatial.transform import Rotation

from . import agents, limits as L
from .resting import resting_pose
from . import mesh_source
from .errors import ObjmodError

END_EFFECTORS = ("gripper3", "barrett")
ARM_JOINTS = 6
PART_KEYS = {"id", "box", "boxes", "source", "scale", "density", "xyz", "rpy", "yaw", "on", "xy",
             "level", "support"}
MAX_BYTES = 1 << 20     # a scene file (its meshes are files of their own)
MAX_PARTS = 1000


@dataclass(frozen=True)
class Part:
    """One object of a scene: its mesh (object frame, scaled) and its pose in the world."""

    id: str
    source: str
    vertices: np.ndarray
    faces: np.ndarray
    pose: np.ndarray                # 4x4
    fixed: bool = False
    support: bool = False
    density: float = 0.0            # 0: ObjMod's default


@dataclass(frozen=True)
class RobotStart:
    end_effector: str = "gripper3"
    base: tuple = (0.0, 0.0, 0.0)   # x, y, theta
    arm: tuple | None = None        # j1..j6, None: the robot's neutral arm

    def joints(self) -> tuple[list[str], list[float]]:
        """(names, positions) of the start, as in /qarm/state."""
        names = ["base_x", "base_y", "base_theta"]
        values = list(self.base)
        if self.arm is not None:
            names += [f"j{i + 1}" for i in range(ARM_JOINTS)]
            values += list(self.arm)
        return names, [float(v) for v in values]


@dataclass(frozen=True)
class Scene:
    path: str
    objects: list[Part] = field(default_factory=list)    # fixed parts first, then movable ones
    robot_start: RobotStart = RobotStart()
    robots: dict = field(default_factory=dict)   # more robots: {instance: RobotStart} (agents.py)
    human: tuple | None = None                   # a human's (x, y, theta)
    unseen: list[Part] = field(default_factory=list)   # in the world, not in the world model (the camera's truth)

    def start_of(self, instance: str, first: str = "qarm") -> RobotStart:
        """The start of robot `instance` (the first robot's is `robot`)."""
        return self.robot_start if instance == first else self.robots[instance]

    @property
    def fixed(self) -> list[Part]:
        return [p for p in self.objects if p.fixed]

    @property
    def movable(self) -> list[Part]:
        return [p for p in self.objects if not p.fixed]

    def part(self, id: str) -> Part:
        for p in self.objects:
            if p.id == id:
                return p
        raise KeyError(id)


class _Yaml12Bools(yaml.SafeLoader):
    """YAML with only true/false as booleans (YAML 1.2): `on: table` keeps its key "on"."""


_Yaml12Bools.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Yaml12Bools.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                   list("tTfF"))


def bad(where: str, detail: str) -> ObjmodError:
    return ObjmodError("objmod::bad_scene", f"{where}: {detail}")


def _limited(where: str, check, *args):
    """A limit of limits.py, refused as a bad scene at `where`."""
    try:
        check(*args)
    except ObjmodError as e:
        raise bad(where, e.detail) from None


def load(path: str, limits: L.Limits = L.Limits()) -> Scene:
    """Read a scene file; ObjmodError (objmod::unreadable_scene, objmod::bad_scene, or the
    mesh's own exception) if it cannot be read."""
    try:
        if os.path.getsize(path) > MAX_BYTES:
            raise bad(path, f"{os.path.getsize(path)} bytes > {MAX_BYTES}: a scene file is small")
        with open(path) as f:
            doc = yaml.load(f, Loader=_Yaml12Bools) or {}
    except (OSError, yaml.YAMLError) as e:
        raise ObjmodError("objmod::unreadable_scene", f"{path}: {e}") from None
    if not isinstance(doc, dict) or set(doc) - {"robot", "robots", "human", "fixed", "objects", "unseen"}:
        raise bad(path, "a scene is a mapping of robot, robots, human, fixed, objects, unseen")
    base_dir = os.path.dirname(os.path.abspath(path))
    entries = {k: doc.get(k) or [] for k in ("fixed", "objects", "unseen")}
    if not all(isinstance(v, list) for v in entries.values()) or sum(map(len, entries.values())) > MAX_PARTS:
        raise bad(path, f"fixed and objects are lists of at most {MAX_PARTS} entries in all")
    fixed = [_part(e, base_dir, f"{path}: fixed[{i}]", True, {}, limits) for i, e in enumerate(entries["fixed"])]
    supports = {p.id: p for p in fixed if p.support}
    movable = [_part(e, base_dir, f"{path}: objects[{i}]", False, supports, limits)
               for i, e in enumerate(entries["objects"])]
    unseen = [_part(e, base_dir, f"{path}: unseen[{i}]", False, supports, limits)
              for i, e in enumerate(entries["unseen"])]
    parts = fixed + movable
    ids = [p.id for p in parts + unseen]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise bad(path, f"ids used twice: {dup}")
    return Scene(path=os.path.abspath(path), objects=parts, robot_start=_robot(doc.get("robot"), path),
                 robots=agents.robots(doc, path, _robot), human=agents.human(doc, path, _numbers), unseen=unseen)


def to_obstacles(scene: Scene) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """The fixed parts as (id, vertices, faces, 4x4 pose): imap_robots.scene.Scene's obstacles."""
    return [(p.id, p.vertices, p.faces, p.pose) for p in scene.fixed]


# parsing -----------------------------------------------------------------------------------------
def _numbers(where, key, value, n):
    try:
        out = [float(v) for v in value]
    except (TypeError, ValueError):
        out = []
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise bad(where, f"{key} must be {n} finite numbers, got {value!r}")
    return out


def _number(where, key, value):
    return _numbers(where, key, [value], 1)[0]


def _pose(e, where) -> np.ndarray:
    if "rpy" in e and "yaw" in e:
        raise bad(where, "give rpy or yaw, not both")
    rpy = _numbers(where, "rpy", e["rpy"], 3) if "rpy" in e else [0.0, 0.0, _number(where, "yaw", e.get("yaw", 0.0))]
    pose = np.eye(4)
    pose[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    pose[:3, 3] = _numbers(where, "xyz", e.get("xyz", [0.0, 0.0, 0.0]), 3)
    _limited(where, L.check_position, pose[:3, 3], "xyz")
    return pose


def _boxes(e, where):
    """A union of boxes (one watertight mesh): each {box: [sx, sy, sz], xyz: [..], rpy/yaw}."""
    items = e["boxes"]
    if not isinstance(items, list) or not items:
        raise bad(where, "boxes must be a non-empty list of {box, xyz}")
    meshes = []
    for k, b in enumerate(items):
        w = f"{where}.boxes[{k}]"
        if not isinstance(b, dict) or "box" not in b or set(b) - {"box", "xyz", "rpy", "yaw"}:
            raise bad(w, "each item is {box: [sx, sy, sz], xyz: [x, y, z], rpy or yaw}")
        size = _numbers(w, "box", b["box"], 3)
        _limited(w, L.check_box, "box", size)
        meshes.append(trimesh.creation.box(extents=size, transform=_pose(b, w)))
    mesh = meshes[0] if len(meshes) == 1 else trimesh.boolean.union(meshes, engine="manifold")
    return np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)


def _mesh(e, base_dir, where, limits):
    given = [k for k in ("box", "boxes", "source") if k in e]
    if len(given) != 1:
        raise bad(where, "give exactly one of box, boxes, source")
    if "box" in e:
        size = _numbers(where, "box", e["box"], 3)
        _limited(where, L.check_box, "box", size)
        return "box:" + ",".join(f"{s:g}" for s in size), *mesh_source.box(size)
    if "boxes" in e:
        return "boxes", *_boxes(e, where)
    source = str(e["source"])
    try:
        v, f = mesh_source.read(source, base_dir, limits)
    except ObjmodError as err:
        raise ObjmodError(err.name, f"{where}: {err.detail}") from None
    return source, v, f


def _part(e, base_dir, where, fixed: bool, supports: dict, limits: L.Limits) -> Part:
    if not isinstance(e, dict) or not isinstance(e.get("id"), str) or not e["id"]:
        raise bad(where, "each entry is a mapping with a non-empty id")
    _limited(where, L.check_id, e["id"])
    where = f"{where} ({e['id']})"
    unknown = set(e) - PART_KEYS
    if unknown:
        raise bad(where, f"unknown key(s) {sorted(unknown)}; known: {sorted(PART_KEYS)}")
    if fixed and ({"on", "xy", "level"} & set(e)):
        raise bad(where, "fixed parts take a pose (xyz + rpy/yaw), not on/xy")
    if not fixed and "support" in e:
        raise bad(where, "only fixed parts are supports")
    source, v, f = _mesh(e, base_dir, where, limits)
    scale = _number(where, "scale", e.get("scale", 1.0))
    density = _number(where, "density", e.get("density", 0.0))
    if scale <= 0:
        raise bad(where, f"scale must be > 0, got {scale}")
    _limited(where, L.check_scale_density, scale, density)
    v = v * scale
    _limited(where, L.check_extent, source, v)
    if "on" in e:
        if {"xyz", "rpy"} & set(e):
            raise bad(where, "on + xy + yaw places an object: no xyz/rpy with it")
        if e["on"] not in supports:
            raise bad(where, f"on: {e['on']!r} is not a support (supports: {sorted(supports)})")
        xy = _numbers(where, "xy", e.get("xy", [0.0, 0.0]), 2)
        yaw = _number(where, "yaw", e.get("yaw", 0.0))
        level = e.get("level", -1)
        if not isinstance(level, int):
            raise bad(where, f"level must be an integer, got {level!r}")
        try:
            pose = resting_pose(v, supports[e["on"]], xy, yaw, level)
        except ValueError as err:
            raise bad(where, str(err)) from None
    else:
        pose = _pose(e, where)
    return Part(id=e["id"], source=source, vertices=v, faces=f, pose=pose, fixed=fixed,
                support=bool(e.get("support", False)), density=density)


def _robot(r, path, where=None) -> RobotStart:
    where = where or f"{path}: robot"
    if r is None:
        return RobotStart()
    if not isinstance(r, dict) or set(r) - {"end_effector", "base", "arm"}:
        raise bad(where, "robot is {end_effector, base: [x, y, theta], arm: [j1..j6]}")
    ee = r.get("end_effector", "gripper3")
    if ee not in END_EFFECTORS:
        raise bad(where, f"unknown end effector {ee!r} (one of {', '.join(END_EFFECTORS)})")
    base = tuple(_numbers(where, "base", r.get("base", [0.0, 0.0, 0.0]), 3))
    arm = tuple(_numbers(where, "arm", r["arm"], ARM_JOINTS)) if "arm" in r else None
    return RobotStart(end_effector=ee, base=base, arm=arm)
