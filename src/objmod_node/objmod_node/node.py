"""ObjMod: the world model, object models and locations (thesis 2.1.1-2.1.2, 5.2.3, Fig. 5.4),
as a GenoM module; nobody else holds where objects are. Its posters (publish): /objmod/poses, every
model without its mesh, at every change (IMAP, gP, fingm read it); /objmod/meshes, every model's
mesh as flat arrays keyed by (id, revision), when a model changes (gP, fingm); /objmod/objects,
the whole models (the contract's poster, for other readers).

`imap list --gen objmod` prints its declaration (the GenoM .gen text, rendered from `component`).

Every request is quick (a YCB mesh loads in ~0.1 s): all are control requests. Inputs are held to
the limits of limits.py before any work (parameters max_faces, max_file_bytes); fixed furniture
(a scene's fixed parts) is neither replaced by load_object nor moved by set_object_pose.
"""
from __future__ import annotations

import functools
import os
import threading
from types import SimpleNamespace

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, JointState

from genom import ETHER, Activity, BadInput, Client, Component, Control, GenomError, Input, Poster, Task
from imap_interfaces.msg import ObjectModel, Objects
from imap_interfaces.srv import (Attach, Capture, Detach, LoadObject, LoadScene, ModelFromViews, PlanPath,
                                 SetObjectPose, TrackPath)
from genom import convert
from imap_robots import load

from . import from_views
from . import limits as L
from . import mesh_source, model, scene_file
from .errors import ObjmodError
from .msgs import FLAT, LIGHT, WHOLE, MessageCache
from .world import World

MESH_ERRORS = ["unreadable_mesh", "empty_mesh", "no_volume", "not_watertight", "too_large"]



def _path(path: str) -> str:
    """A relative path from the working directory, else from the project root (IMAP_ROOT)."""
    if os.path.isabs(path) or os.path.exists(path) or "IMAP_ROOT" not in os.environ:
        return path
    return os.path.join(os.environ["IMAP_ROOT"], path)


def _scene_models(path: str, limits: L.Limits):
    scene = scene_file.load(_path(path), limits)
    return scene, [model.build(p.id, p.source, p.vertices, p.faces, p.pose, p.density, p.fixed, p.support)
                   for p in scene.objects]


def publish_unseen(c) -> None:
    """/objmod/unseen: the simulated world's objects nobody has modelled (a scene's `unseen`), meshes
    as flat arrays in their object frames: what the camera sees besides the world model."""
    with c.ids.lock:
        parts = list(c.ids.unseen)
    msg = Objects(objects=[ObjectModel(id=p.id, source=p.source, pose=convert.pose_msg(p.pose))
                           for p in parts])
    for out, p in zip(msg.objects, parts):
        out.vertices, out.triangles = convert.flat_mesh(p.vertices, p.faces)
    msg.header.stamp, msg.header.frame_id = c.module.node.get_clock().now().to_msg(), "world"
    c.write("unseen", msg)


def init(m):
    ids = SimpleNamespace(world=World(), cache=MessageCache(), lock=threading.Lock(), writing=threading.Lock(),
                          robots={m.params.qarm: (load(m.params.end_effector), "state"),
                                  m.params.qarm2: (load(m.params.end_effector2), "state2")}, last_states={},
                          limits=L.Limits(int(m.params.max_faces), int(m.params.max_file_bytes)),
                          mesh_keys=None, objects_stale=False, unseen=[])
    if m.params.scene:
        try:
            scene, models = _scene_models(m.params.scene, ids.limits)
        except ObjmodError as e:
            raise RuntimeError(f"objmod: cannot load scene {m.params.scene!r}: {e}") from None
        ids.world.replace(models)
        ids.unseen = list(scene.unseen)
    m.ids = ids
    publish(m)
    publish_unseen(m)
    return ids


def publish(c, moving: bool = False) -> None:
    """Write the posters after a change (issue 14, "posters stay small"): /objmod/meshes (every
    model, its mesh as flat arrays) when a model changed (the set of (id, revision)), then
    /objmod/poses (every model without its mesh); /objmod/objects (every model whole: the
    contract's poster) too, except for the moves of a held object (`moving`) while nobody reads it
    (then written at the next period it has a reader).

    One publish at a time (`ids.writing`), built and written in turn: the follow task's posters,
    built before a detach and written after the detach's, left the latched /objmod/objects saying
    the object was still held (a full run's bag). The world's lock is held only while building."""
    ids = c.ids
    with ids.writing:
        with ids.lock:
            models = [(x, ids.world.attached.get(x.id)) for x in ids.world.models.values()]
            ids.cache.forget_others([x.id for x, _ in models])
            keys = [(x.id, x.revision) for x, _ in models]
            forms = [LIGHT] + ([FLAT] if keys != ids.mesh_keys else [])
            ids.mesh_keys, ids.objects_stale = keys, moving and not _readers(c, "objects")
            if not ids.objects_stale:
                forms.append(WHOLE)
            msgs = {form: Objects(objects=[ids.cache.model_msg(x, in_tool, form, ids.world.holders.get(x.id))
                                           for x, in_tool in models]) for form in forms}
        stamp = c.module.node.get_clock().now().to_msg()
        for form, poster in ((FLAT, "meshes"), (LIGHT, "poses"), (WHOLE, "objects")):
            if form in msgs:
                msgs[form].header.stamp, msgs[form].header.frame_id = stamp, "world"
                c.write(poster, msgs[form])


def _readers(c, poster: str) -> int:
    return c.module.node.count_subscribers(f"{c.module.node.get_fully_qualified_name()}/{poster}")


def _tool_pose(robot, state: JointState) -> np.ndarray:
    """The tool frame in the world for a robot state (joints this robot lacks are ignored)."""
    return robot.frame_pose(convert.known_configuration(robot, state), "tool")


def _robot(c, name: str):
    """(instance, tool pose or None) of a request's robot ("": the first, parameter qarm), or of the
    human (parameter human: its hand poster, the hand's grasp frame)."""
    name = name or c.params.qarm
    if name == c.params.human:
        hand = c.read("hand")
        return name, None if hand is None else convert.pose_matrix(hand.pose)
    if name not in c.ids.robots:
        raise BadInput(f"unknown robot {name!r} (one of {sorted(c.ids.robots)}, or {c.params.human})")
    robot, poster = c.ids.robots[name]
    state = c.read(poster)
    return name, None if state is None else _tool_pose(robot, state)


def follow(c) -> None:
    """Permanent codel: attached objects follow their leading robot's tool on each new state of it
    (the human's hand on each new hand poster); a stale /objmod/objects is written once it has a
    reader."""
    ids, moved = c.ids, []
    if ids.objects_stale and _readers(c, "objects"):
        publish(c)
    for name, (robot, poster) in ids.robots.items():
        state = c.read(poster)
        if state is None or state is ids.last_states.get(name):
            continue
        ids.last_states[name] = state
        with ids.lock:
            if any(ids.world.leader(k) == name for k in ids.world.attached):
                moved += ids.world.follow(_tool_pose(robot, state), name)
    hand = c.read("hand")   # the human's hand (the human module's poster)
    if hand is not None and hand is not ids.last_states.get(c.params.human):
        ids.last_states[c.params.human] = hand
        with ids.lock:
            moved += ids.world.follow(convert.pose_matrix(hand.pose), c.params.human)
    if moved:
        publish(c, moving=True)


def limited(validator):
    """A validator whose limits.py refusals are the request's genom::bad_input."""
    @functools.wraps(validator)
    def check(c):
        try:
            validator(c)
        except ObjmodError as e:
            raise BadInput(e.detail) from None
    return check


@limited
def check_id(c):
    L.check_id(c.req.id)


@limited
def check_load_object(c):
    L.check_id(c.req.id)
    L.check_text("source", c.req.source)
    L.check_pose(c.req.pose)
    L.check_scale_density(c.req.scale, c.req.density)


@limited
def check_set_object_pose(c):
    L.check_id(c.req.id)
    L.check_pose(c.req.pose)


@limited
def check_detach(c):
    L.check_id(c.req.id)
    if c.req.set_pose:
        L.check_pose(c.req.pose)


@limited
def check_model_from_views(c):
    L.check_views_request(c.req)
    with c.ids.lock:
        _not_furniture(c.ids.world, c.req.id, "replaced")
        c.ids.world._not_attached(c.req.id, "replacing it")


def views_published(a):
    """The last codel of model_from_views: the posters, with the new model and without the unseen
    objects it now models."""
    publish(a)
    publish_unseen(a)
    return ETHER


@limited
def check_load_scene(c):
    L.check_text("path", c.req.path)


def _not_furniture(world: World, id: str, doing: str) -> None:
    if id in world.models and world.models[id].fixed:
        raise ObjmodError("objmod::fixed", f"{id!r} is fixed furniture of the scene: it cannot be {doing} "
                          "(load another scene to change the furniture)")


def load_object(c):
    r = c.req
    library = r.source.startswith(("ycb:", "box:"))
    with c.ids.lock:
        _not_furniture(c.ids.world, r.id, "replaced")   # before the work, and again after it
    v, f = mesh_source.read(r.source if library else _path(r.source), limits=c.ids.limits)
    v = v * (r.scale or 1.0)
    L.check_extent(r.source, v)
    obj = model.build(r.id, r.source, v, f, convert.pose_matrix(r.pose), r.density, r.fixed)
    with c.ids.lock:
        _not_furniture(c.ids.world, r.id, "replaced")
        c.ids.world.load(obj)
        c.rep.object = c.ids.cache.model_msg(obj)
    c.rep.detail = obj.note
    publish(c)


def load_scene(c):
    unseen = []
    if c.req.path:
        scene, models = _scene_models(c.req.path, c.ids.limits)
        names, positions = scene.robot_start.joints()
        c.rep.robot_start = JointState(name=names, position=positions)
        unseen = list(scene.unseen)
    else:
        models = []   # an empty path: an empty world
    with c.ids.lock:
        c.ids.world.replace(models)
        c.ids.unseen = unseen
    c.rep.ids = [x.id for x in models]
    publish(c)
    publish_unseen(c)


def set_object_pose(c):
    with c.ids.lock:
        _not_furniture(c.ids.world, c.req.id, "moved")
        c.ids.world.set_pose(c.req.id, convert.pose_matrix(c.req.pose))
    publish(c)


def attach(c):
    robot, tool = _robot(c, c.req.robot)
    with c.ids.lock:
        offset = c.ids.world.attach(c.req.id, tool, robot)
    c.rep.object_in_tool = convert.pose_msg(offset)
    publish(c)


def detach(c):
    robot = _robot(c, c.req.robot)[0] if c.req.robot else ""
    with c.ids.lock:
        leader = c.ids.world.leader(c.req.id)
        if leader:   # where its leader's tool is now
            tool = _robot(c, leader)[1]
            if tool is not None:
                c.ids.world.follow(tool, leader)
        pose = c.ids.world.detach(c.req.id, convert.pose_matrix(c.req.pose) if c.req.set_pose else None, robot)
    c.rep.pose = convert.pose_msg(pose)
    publish(c)


component = Component(
    name="objmod",
    parameters={"scene": "", "end_effector": "gripper3", "qarm": "qarm", "follow_period": 0.1,
                "end_effector2": "gripper3", "qarm2": "qarm2",   # a second robot (hand-over)
                "human": "human",                                 # the human receiver's module
                "camera": "camera", "gp": "gp", "xarm": "xarm",   # model_from_views' modules
                "view_radius": from_views.RADIUS,                 # m, the NBV semi-sphere's radius
                "view_max_faces": from_views.MAX_FACES,           # a model from views is decimated to this
                "max_faces": L.Limits.max_faces, "max_file_bytes": L.Limits.max_file_bytes},
    init=init,
    inputs=[Input("state", "/{qarm}/state", JointState, at_start=True),
            Input("state2", "/{qarm2}/state", JointState, at_start=True),
            Input("hand", "/{human}/hand", PoseStamped, at_start=True),
            Input("camera_info", "/{camera}/info", CameraInfo, at_start=True)],
    clients=[Client("plan_path", PlanPath, "/{gp}/plan_path"), Client("track_path", TrackPath, "/{xarm}/track_path"),
             Client("capture", Capture, "/{camera}/capture")],
    posters=[Poster("objects", Objects), Poster("meshes", Objects), Poster("poses", Objects),
             Poster("unseen", Objects)],
    tasks=[Task("follow", period=0.1, permanent=follow, period_parameter="follow_period"),
           Task("views", period=0.05)],
    services=[
        Control("load_object", LoadObject, load_object, validate=check_load_object,
                throws=MESH_ERRORS + ["fixed", "attached"]),
        Control("load_scene", LoadScene, load_scene, validate=check_load_scene,
                throws=["unreadable_scene", "bad_scene", "attached"] + MESH_ERRORS),
        Control("set_object_pose", SetObjectPose, set_object_pose, validate=check_set_object_pose,
                throws=["unknown_object", "fixed", "attached"]),
        Control("attach", Attach, attach, validate=check_id,
                throws=["unknown_object", "fixed", "attached", "no_robot_state"]),
        Control("detach", Detach, detach, validate=check_detach, throws=["unknown_object", "not_attached"]),
        Activity("model_from_views", ModelFromViews, task="views", interrupts=["model_from_views"],
                 validate=check_model_from_views,
                 throws=["no_robot_state", "no_camera", "unreachable_views", "no_object_seen", "execution_failed",
                         "capture_failed", "fixed", "attached"] + MESH_ERRORS,
                 codels={"start": from_views.start, "choose": from_views.choose, "plan": from_views.plan,
                         "move": from_views.move, "capture": from_views.capture, "surface": from_views.finish,
                         "publish": views_published}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
