"""ObjMod's model_from_views activity: an object's model built from the wrist camera's views
(thesis 5.2.3, Fig. 5.4: the NBV module and the stereo camera on the arm).

The codels, in order (a GenoM activity of ObjMod's `views` task):
- start: the region (a box on a support, or a free box), its volume (tsdf.Volume, the support plane
  as its floor) and the semi-sphere's cells around it (views.cells);
- choose: the next best view (views.next_best: the cell that sees the most unknown surface), and a
  whole-robot configuration holding the camera there (view_reach, collision-free in the known world
  with the region's box as an obstacle); a cell with none is given up;
- plan: gP's PP_op (/gp/plan_path) to that configuration (the region's box an obstacle); a cell
  without a path is given up;
- move: xarm's /xarm/track_path along it (a real motion of the robot);
- capture: /camera/capture, fused into the volume; again from choose until the views asked for, the
  coverage target or the most views;
- surface: the closed surface (surface.closed_surface: marching cubes, closed against the support
  plane, decimated), checked and loaded as any model, its source "views:<n>"; the unseen objects of
  the simulation in the region are then the model's (dropped from /objmod/unseen).
Nothing in the world model changes before the last codel; a refusal leaves it as it was.
"""
from __future__ import annotations

import time

import numpy as np
import trimesh

from genom import GenomError, Pause, convert
from imap_interfaces.msg import ObjectModel
from imap_interfaces.srv import Capture, PlanPath, TrackPath
from sensor_msgs.msg import JointState

from camera_node.node import depth_of, intrinsics_of
from imap_core.raycast import Caster
from imap_robots.scene import Scene

from . import surface, tsdf, view_reach, views
from . import model
from .errors import ObjmodError

DEFAULT_SIZE = 0.3          # m, the region's box side
RADIUS = 0.45               # m, the semi-sphere's radius (the camera's distance to the region's centre)
DEFAULT_VIEWS = 12         # the bleach cleanser's cap needs 12 (10 leave a 5 mm speck); coverage is no
                           # predictor of the error (a mug levels off at 0.85-0.89 with its undercut unseen)
MAX_VIEWS = 12
MAX_FACES = 10000           # a model from views: smooth at 2 mm voxels, as light as a YCB mesh for gP
PLAN_BUDGET = 5.0           # s, gP's budget for one view's path
CALL_TIMEOUT = {"plan": 30.0, "move": 120.0, "capture": 10.0}


def _floor(c, support_id: str, x: float, y: float) -> float:
    """The support's top under (x, y): a ray cast down onto its mesh."""
    try:
        support = c.ids.world.get(support_id)
    except ObjmodError as e:
        raise GenomError("genom::bad_input", e.detail) from None
    if not support.support:
        raise GenomError("genom::bad_input", f"{support_id!r} is not a support (a fixed part with support: true)")
    v = support.vertices @ support.pose[:3, :3].T + support.pose[:3, 3]
    caster = Caster(trimesh.Trimesh(v, support.faces, process=False))
    hit, points, _, _ = caster.first([[x, y, v[:, 2].max() + 1.0]], [[0.0, 0.0, -1.0]])
    if not hit[0]:
        raise GenomError("genom::bad_input", f"the point ({x:g}, {y:g}) is not above the support {support_id!r}")
    return float(points[0, 2])


def region(c, req):
    """(lower, upper, floor z) of the region box in the world."""
    size = np.array([req.size.x, req.size.y, req.size.z], float)
    size = np.where(size > 0, size, DEFAULT_SIZE)
    centre = np.array([req.point.x, req.point.y, req.point.z], float)
    if req.support:
        with c.ids.lock:
            floor = _floor(c, req.support, centre[0], centre[1])
        lower = np.array([centre[0] - size[0] / 2, centre[1] - size[1] / 2, floor])
    else:
        lower = centre - size / 2
        floor = float(lower[2])
    return lower, lower + size, floor


def _region_box(lower, upper):
    """The region's box as (name, vertices, faces, pose): an obstacle of the views' configurations."""
    box = trimesh.creation.box(extents=upper - lower)
    pose = np.eye(4)
    pose[:3, 3] = (lower + upper) / 2
    return "region", np.asarray(box.vertices), np.asarray(box.faces), pose


def _obstacles(c, region, exclude: str):
    """The known world (furniture and models, the one being rebuilt aside) and the region's box."""
    with c.ids.lock:
        out = [(x.id, x.vertices, x.faces, x.pose) for x in c.ids.world.models.values()
               if x.id != exclude and x.id not in c.ids.world.attached]
    return out + [region]


def _region_msg(region) -> ObjectModel:
    """The region's box as an extra obstacle of gP's path planning."""
    name, v, f, pose = region
    msg = ObjectModel(id=name, source="box", pose=convert.pose_msg(pose), fixed=True)
    msg.mesh = convert.mesh_msg(v, f)
    return msg


def _state(a):
    robot = a.ids.robots[a.params.qarm][0]
    state = a.expect("state")
    if state is None:
        raise GenomError("objmod::no_robot_state", f"nothing received on /{a.params.qarm}/state yet")
    return robot, convert.known_configuration(robot, state)


def start(a):
    r, L = a.req, a.local
    L.t0 = time.perf_counter()
    L.lower, L.upper, L.floor = region(a, r)
    info = a.expect("camera_info")
    if info is None:
        raise GenomError("objmod::no_camera", f"nothing received on /{a.params.camera}/info: is the camera running?")
    L.k = intrinsics_of(info)
    L.volume = tsdf.Volume(L.lower, L.upper, r.voxel or None, floor=L.floor)
    L.target = (L.lower + L.upper) / 2
    L.target[2] = L.floor + (L.upper[2] - L.floor) / 3
    L.cells = views.cells(L.target, a.params.view_radius)
    L.taken, L.refused, L.poses = [], set(), []
    L.rng = np.random.default_rng(r.seed)
    box = _region_box(L.lower, L.upper)
    L.scene = Scene(a.ids.robots[a.params.qarm][0], _obstacles(a, box, r.id))
    L.region_msg = _region_msg(box)
    L.capture_s = L.motion_s = L.fusion_s = 0.0
    L.want = r.views or (0 if r.coverage else DEFAULT_VIEWS)
    L.max_views = r.max_views or max(MAX_VIEWS, r.views)
    L.coverage_target = r.coverage
    return "choose"


def _done(L) -> bool:
    n = len(L.taken)
    if n >= L.max_views:
        return True
    if L.want:
        return n >= L.want
    return n >= 2 and L.volume.coverage() >= L.coverage_target


def choose(a):
    L = a.local
    L.mark = time.perf_counter()       # a view's motion: its choice, IK, path and motion
    robot, q = _state(a)
    while True:
        i = views.next_best(L.volume, L.cells, L.k, L.taken, L.refused, target=L.target)
        if i is None:
            L.motion_s += time.perf_counter() - L.mark
            if not L.taken:
                raise GenomError("objmod::unreachable_views",
                                 f"none of the {len(L.cells)} view cells around ({L.target[0]:.3f}, {L.target[1]:.3f}, "
                                 f"{L.target[2]:.3f}) is reachable by the robot ({len(L.refused)} given up)")
            return "surface"
        look = views.look_at(L.cells[i], L.target)
        found = view_reach.view_configuration(robot, L.scene, look, q, L.target, L.rng)
        if found is not None:
            break
        L.refused.add(i)
    L.cell, (L.goal, L.view) = i, found
    return "plan"


def plan(a):
    L = a.local
    robot = a.ids.robots[a.params.qarm][0]
    joints = [n for n in robot.names if n not in robot.finger_names]
    goal = JointState(name=joints, position=[float(L.goal[robot.index[n]]) for n in joints])
    req = PlanPath.Request(goal=goal, end_effector=robot.end_effector, obstacles=[L.region_msg],
                           seed=int(a.req.seed), time_budget=PLAN_BUDGET, robot=a.params.qarm)
    rep = a.wait_reply("plan_path", req, CALL_TIMEOUT["plan"])
    if isinstance(rep, Pause):
        return rep
    if not rep.success:
        L.refused.add(L.cell)
        L.motion_s += time.perf_counter() - L.mark
        return "choose"
    L.path = rep.path
    return "move"


def move(a):
    L = a.local
    rep = a.wait_reply("track_path", TrackPath.Request(path=L.path, joint_space=True), CALL_TIMEOUT["move"])
    if isinstance(rep, Pause):
        return rep
    L.motion_s += time.perf_counter() - L.mark
    if not rep.success:
        raise GenomError("objmod::execution_failed", f"the motion to view {len(L.taken) + 1}: {rep.exception}: {rep.detail}")
    L.mark = time.perf_counter()
    return "capture"


def capture(a):
    L = a.local
    seed = (int(a.req.seed) * 1000 + len(L.taken) + 1) % 2**31 or 1
    rep = a.wait_reply("capture", Capture.Request(seed=seed), CALL_TIMEOUT["capture"])
    if isinstance(rep, Pause):
        return rep
    L.capture_s += time.perf_counter() - L.mark
    if not rep.success:
        raise GenomError("objmod::capture_failed", f"view {len(L.taken) + 1}: {rep.exception}: {rep.detail}")
    t = time.perf_counter()
    L.volume.integrate(depth_of(rep.depth), L.k, convert.pose_matrix(rep.camera_pose))
    L.fusion_s += time.perf_counter() - t
    L.taken.append(L.cell)
    L.poses.append(rep.camera_pose)
    return "surface" if _done(L) else "choose"


def finish(a):
    L, r = a.local, a.req
    t = time.perf_counter()
    try:
        v, f = surface.closed_surface(L.volume, max_faces=int(a.params.view_max_faces))
    except surface.NothingSeen as e:
        raise GenomError("objmod::no_object_seen", f"{len(L.taken)} views of the region: {e}") from None
    except ObjmodError as e:
        raise GenomError(e.name, f"the surface from {len(L.taken)} views: {e.detail}") from None
    L.fusion_s += time.perf_counter() - t
    pose = np.eye(4)
    pose[:3, 3] = [(v[:, 0].min() + v[:, 0].max()) / 2, (v[:, 1].min() + v[:, 1].max()) / 2, v[:, 2].min()]
    try:
        obj = model.build(r.id, f"views:{len(L.taken)}", v - pose[:3, 3], f, pose, r.density)
    except ObjmodError as e:
        raise GenomError(e.name, f"the reconstructed surface: {e.detail}") from None
    with a.ids.lock:
        a.ids.world.load(obj)
        a.ids.unseen = [p for p in a.ids.unseen if not _inside(p, L.lower, L.upper)]
        a.rep.object = a.ids.cache.model_msg(obj)
    rep = a.rep
    rep.views_taken, rep.views_unreachable = len(L.taken), len(L.refused)
    rep.coverage, rep.view_poses = float(L.volume.coverage()), L.poses
    rep.capture_seconds, rep.motion_seconds, rep.fusion_seconds = L.capture_s, L.motion_s, L.fusion_s
    rep.seconds = time.perf_counter() - L.t0
    rep.detail = (f"{r.id}: {len(f)} facets from {len(L.taken)} views ({len(L.refused)} cells given up), "
                  f"coverage {rep.coverage:.2f}, volume {obj.mass / (r.density or model.DEFAULT_DENSITY) * 1e6:.0f} cm^3")
    return "publish"


def _inside(part, lower, upper) -> bool:
    """Is an unseen object's box centre (world) in the region?"""
    v = part.vertices @ part.pose[:3, :3].T + part.pose[:3, 3]
    centre = (v.min(0) + v.max(0)) / 2
    return bool(np.all(centre >= lower) and np.all(centre <= upper))
