"""Hypothesis strategies of hostile requests to every module's services (issue 14's fuzz test):
NaN/inf, extremes, wrong lengths, unknown ids, degenerate and oversized meshes. Each request is
(service, srv type, fields, posters a success may change). The graph is graphs/imap.yaml with
the kitchen scene: a few valid requests are drawn too (they run, briefly)."""
from __future__ import annotations

import math
import os

import numpy as np
from hypothesis import strategies as st

from geometry_msgs.msg import Point, Pose, Vector3
from imap_interfaces.msg import Grasp, ObjectModel
from imap_interfaces.srv import (AbortActivity, Attach, Capture, CheckCompatibility, Close, Decompose, Detach,
                                 Goto, LoadObject, LoadScene, ModelFromViews, Open, PickAndPlace, PlanDoubleGrasp,
                                 PlanGrasp, PlanGraspSet, PlanPath, Regrasp, SetObjectPose, StablePlacements, Stop,
                                 Track, TrackPath)
from sensor_msgs.msg import JointState
from shape_msgs.msg import Mesh, MeshTriangle
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

KITCHEN = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "scenes", "kitchen.yaml")
OVERSIZED_FACES = 600_000   # above ObjMod's and gP's 500k-face limit
ARM = [f"j{i}" for i in range(1, 7)]
JOINTS = ["base_x", "base_y", "base_theta", *ARM, "finger_a", "finger_b"]
IDS = ["soup_can", "kitchen_table", "living_table", "", "nope", "x" * 300, "a b", "../etc/passwd", "ü", "-x", "."]
ALL = {"/objmod/objects", "/qarm/state", "/fingm/state", "/gp/grasp", "/gp/path", "/xarm/trajectory",
       "/imap/state"}
# what an arm motion changes: fingm reports the finger joints qarm moves, and an object an earlier
# attach of the run left held follows the tool in ObjMod's world
ARM_STATE = {"/qarm/state", "/fingm/state", "/objmod/objects"}

SPECIAL = [math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -5e-324, 0.0, -0.0, 1e-12, 1e9, -1e9]
weird = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True))
small = st.floats(-3.0, 3.0)
number = st.one_of(small, weird)
ident = st.one_of(st.sampled_from(IDS), st.text(st.characters(exclude_categories=("Cs",), exclude_characters="\0"),
                                                max_size=70))
# gP and the supervisor wait a few seconds for an unknown object to appear on ObjMod's poster: rare
gp_ident = st.sampled_from([""] * 8 + ["soup_can", "kitchen_table", "nope", "x" * 300])
budget = st.sampled_from([0.0, 0.2, -1.0, math.nan, math.inf, 1e308, 5e-324])


@st.composite
def pose(draw, valid_orientation=None):
    p = Pose()
    p.position.x, p.position.y, p.position.z = (draw(number) for _ in range(3))
    if draw(st.booleans()) if valid_orientation is None else valid_orientation:
        q = np.array([draw(small) for _ in range(4)]) + [0, 0, 0, 1e-3]
        q /= np.linalg.norm(q)
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = map(float, q)
    else:
        p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w = (draw(number) for _ in range(4))
    return p


@st.composite
def joint_state(draw):
    names = draw(st.lists(st.one_of(st.sampled_from(JOINTS), ident), max_size=8))
    n = draw(st.sampled_from([len(names)] * 4 + [0, len(names) + 1, max(len(names) - 1, 0)]))
    return JointState(name=names, position=[draw(number) for _ in range(n)])


def _mesh(vertices, faces) -> Mesh:
    m = Mesh()
    m.vertices = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in vertices]
    m.triangles = [MeshTriangle(vertex_indices=[int(a), int(b), int(c)]) for a, b, c in faces]
    return m


_TET = (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float) * 0.05, [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def oversized_mesh() -> Mesh:
    """600k faces of one repeated triangle (a flat message: built once, fast)."""
    m = Mesh()
    m.vertices = [Point(), Point(x=1.0), Point(y=1.0)]
    t = MeshTriangle(vertex_indices=[0, 1, 2])
    m.triangles = [t] * OVERSIZED_FACES
    return m


_OVERSIZED = []


@st.composite
def mesh(draw):
    kind = draw(st.sampled_from(["empty", "tet", "scaled", "collinear", "index", "nan", "duplicate", "random",
                                 "oversized"]))
    v, f = _TET
    if kind == "empty":
        return Mesh()
    if kind == "scaled":
        return _mesh(v * draw(st.sampled_from([1e-9, 1e-300, 1e6, 1e150, 0.0, -1.0])), f)
    if kind == "collinear":
        return _mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], f)
    if kind == "index":
        return _mesh(v, [[0, 1, draw(st.sampled_from([4, 2**31, 2**32 - 1]))]] + f[1:])
    if kind == "nan":
        return _mesh(np.vstack([v[:3], [[draw(weird), 0, 0]]]), f)
    if kind == "duplicate":
        return _mesh(v, f * 3)
    if kind == "random":
        n = draw(st.integers(3, 12))
        pts = [[draw(small) for _ in range(3)] for _ in range(n)]
        return _mesh(pts, [[draw(st.integers(0, n - 1)) for _ in range(3)] for _ in range(draw(st.integers(1, 12)))])
    if kind == "oversized" and draw(st.integers(0, 9)) == 0:   # rare: 600k faces to serialise
        if not _OVERSIZED:
            _OVERSIZED.append(oversized_mesh())
        return _OVERSIZED[0]
    return _mesh(v, f)


def obstacle(draw) -> ObjectModel:
    return ObjectModel(id=draw(ident), mesh=draw(mesh()), pose=draw(pose()))


@st.composite
def trajectory(draw):
    names = draw(st.lists(st.one_of(st.sampled_from(ARM), ident), max_size=6))
    pts = []
    for _ in range(draw(st.integers(0, 4))):
        n = draw(st.sampled_from([len(names)] * 3 + [0, len(names) + 1]))
        p = JointTrajectoryPoint(positions=[draw(number) for _ in range(n)])
        s = draw(st.sampled_from([0, 1, 5, -1, 2**31 - 1]))
        p.time_from_start.sec = s
        pts.append(p)
    return JointTrajectory(joint_names=names, points=pts)


@st.composite
def request(draw):
    """(service, type, fields, posters a success may change) of one hostile request."""
    kind = draw(st.sampled_from(sorted(BUILDERS)))
    return BUILDERS[kind](draw)


def _gp(draw, srv, **extra):
    fields = dict(object_id=draw(gp_ident), mesh=draw(mesh()), end_effector=draw(st.sampled_from(["", "barrett", "x"])),
                  seed=draw(st.integers(0, 2**32 - 1)), **extra)
    return fields


BUILDERS = {
    "objmod/load_object": lambda d: ("/objmod/load_object", LoadObject, dict(
        id=d(ident), source=d(st.one_of(st.sampled_from(
            ["ycb:025_mug", "ycb:nope", "box:0.1,0.1,0.1", "box:1e308,1e308,1e308", "box:nan,1,1", "box:0,0,0",
             "box:-1,1,1", "/dev/zero", "/etc/passwd", "/nonexistent.stl", "", "garbage.obj", "box:"]), ident)),
        pose=d(pose()), scale=d(number), density=d(number), fixed=d(st.booleans())), {"/objmod/objects"}),
    "objmod/load_scene": lambda d: ("/objmod/load_scene", LoadScene, dict(
        path=d(st.sampled_from([KITCHEN, "/nonexistent.yaml", "/etc/passwd", "/dev/null", "x" * 5000]))),
        {"/objmod/objects"}),
    "objmod/set_object_pose": lambda d: ("/objmod/set_object_pose", SetObjectPose, dict(id=d(ident), pose=d(pose())),
                                         {"/objmod/objects"}),
    "objmod/attach": lambda d: ("/objmod/attach", Attach, dict(id=d(ident)), {"/objmod/objects"}),
    "objmod/detach": lambda d: ("/objmod/detach", Detach, dict(id=d(ident), set_pose=d(st.booleans()),
                                                                pose=d(pose())), {"/objmod/objects"}),
    # a valid one takes one view at most (max_views 1): the arm moves, the camera captures, a model may be loaded
    "objmod/model_from_views": lambda d: ("/objmod/model_from_views", ModelFromViews, dict(
        id=d(ident), support=d(st.sampled_from(["", "living_table", "kitchen_table", "shelf", "nope", "x" * 5000])),
        point=Point(x=d(number), y=d(number), z=d(number)), size=Vector3(x=d(number), y=d(number), z=d(number)),
        views=d(st.sampled_from([0, 1, 65, 2**32 - 1])), coverage=d(number),
        max_views=d(st.sampled_from([1, 65, 2**32 - 1])), seed=d(st.integers(0, 2**32 - 1)), density=d(number),
        voxel=d(st.sampled_from([0.0, 1e-4, 0.004, 0.05, math.nan, -1.0, 1e308, 5e-324]))),
        {"/objmod/objects", "/gp/path", "/xarm/trajectory", *ARM_STATE}),
    "camera/capture": lambda d: ("/camera/capture", Capture, dict(
        seed=d(st.integers(0, 2**32 - 1)), noiseless=d(st.booleans())), set()),
    "qarm/goto": lambda d: ("/qarm/goto", Goto, dict(target=d(joint_state()), speed_scale=d(number)), ARM_STATE),
    "qarm/move_fingers": lambda d: ("/qarm/move_fingers", Goto, dict(target=d(joint_state()), speed_scale=d(number)),
                                    ARM_STATE),
    "qarm/track": lambda d: ("/qarm/track", Track, dict(trajectory=d(trajectory())), ARM_STATE),
    "qarm/stop": lambda d: ("/qarm/stop", Stop, {}, ARM_STATE),
    "xarm/track_path": lambda d: ("/xarm/track_path", TrackPath, dict(
        path=d(trajectory()), speed_scale=d(number), dry_run=d(st.booleans()), joint_space=d(st.booleans())),
        {"/xarm/trajectory", *ARM_STATE}),
    "fingm/close": lambda d: ("/fingm/close", Close, dict(intensity=d(number), object_id=d(ident), mesh=d(mesh()),
                                                           pose=d(pose())), {"/fingm/state", "/qarm/state"}),
    "fingm/open": lambda d: ("/fingm/open", Open, {}, {"/fingm/state", "/qarm/state"}),
    "gp/plan_grasp": lambda d: ("/gp/plan_grasp", PlanGrasp, _gp(
        d, PlanGrasp, pose=d(pose()), free_hand=d(st.booleans()), max_grasps=d(st.sampled_from([0, 1, 2**32 - 1])),
        friction=d(number), time_budget=d(budget), decomposition=d(st.sampled_from(["", "x", "inertial_axes"])),
        obstacles=[obstacle(d) for _ in range(d(st.integers(0, 2)))]), {"/gp/grasp", "/gp/path"}),
    "gp/plan_grasp_set": lambda d: ("/gp/plan_grasp_set", PlanGraspSet, _gp(
        d, PlanGraspSet, pose=d(pose()), free_hand=True, friction=d(number), time_budget=d(budget),
        max_grasps=d(st.sampled_from([0, 1, 2**32 - 1]))), {"/gp/grasp", "/gp/path"}),
    "gp/plan_path": lambda d: ("/gp/plan_path", PlanPath, dict(
        start=d(joint_state()), goal=d(joint_state()), end_effector=d(st.sampled_from(["", "barrett", "x"])),
        planner=d(st.sampled_from(["", "prm", "rrt", "x"])), holding=d(gp_ident), depart=d(number),
        approach=d(number), lift=d(number), seed=d(st.integers(0, 2**32 - 1)), time_budget=d(budget)),
        {"/gp/grasp", "/gp/path"}),
    "gp/stable_placements": lambda d: ("/gp/stable_placements", StablePlacements, dict(
        object_id=d(gp_ident), mesh=d(mesh()), support_id=d(ident), near=Point(x=d(number), y=d(number)),
        yaw=d(number), max_placements=d(st.sampled_from([0, 1, 2**32 - 1]))), {"/gp/grasp", "/gp/path"}),
    "gp/check_compatibility": lambda d: ("/gp/check_compatibility", CheckCompatibility, dict(
        object_id=d(gp_ident), grasp=Grasp(object_id=d(ident), end_effector=d(st.sampled_from(["", "barrett", "x"])),
                                        grasp_frame=d(pose()), configuration=d(joint_state())),
        target=d(pose()), seed=d(st.integers(0, 2**32 - 1))), {"/gp/grasp", "/gp/path"}),
    "gp/decompose": lambda d: ("/gp/decompose", Decompose, dict(
        object_id=d(st.sampled_from(["", "nope", "x" * 300])), mesh=d(mesh()),
        method=d(st.sampled_from(["", "x", "inertial_axes", "approximate_convex"])),
        axis=d(st.sampled_from([0, 3, -2, 2**31 - 1])), threshold=d(number)), {"/gp/grasp", "/gp/path"}),
    "gp/plan_double_grasp": lambda d: ("/gp/plan_double_grasp", PlanDoubleGrasp, _gp(
        d, PlanDoubleGrasp, pose=d(pose()), second_end_effector=d(st.sampled_from(["", "x"])), friction=d(number)),
        {"/gp/grasp", "/gp/path"}),
    "gp/regrasp": lambda d: ("/gp/regrasp", Regrasp, dict(
        object_id=d(st.sampled_from(["", "nope", "kitchen_table", "x" * 300])), target=d(pose()),
        support_id=d(ident), near=Point(x=d(number)), end_effector=d(st.sampled_from(["", "x"])),
        seed=d(st.integers(0, 2**32 - 1)), time_budget=d(budget)), {"/gp/grasp", "/gp/path"}),
    "imap/pick_and_place": lambda d: ("/imap/pick_and_place", PickAndPlace, dict(
        object_id=d(st.sampled_from(["", "nope", "kitchen_table", "x" * 300, "a b"])), target=d(pose()),
        support_id=d(ident), end_effector=d(st.sampled_from(["", "x", "human_hand"])),
        seed=d(st.integers(0, 2**32 - 1))), ALL),
    "abort_activity": lambda d: (f"/{d(st.sampled_from(['objmod', 'qarm', 'xarm', 'fingm', 'gp', 'imap', 'camera']))}/abort_activity",
                                 AbortActivity, dict(id=d(st.sampled_from([0, 1, 7, 2**32 - 1]))), ALL),
}
