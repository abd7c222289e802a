"""A recorded run (rosbag2 MCAP) as a rerun recording, on the timeline `bag_time` (log times).

    /objmod/poses, /objmod/meshes     world/objects/<id>      meshes and poses (held: with the tool)
    /objmod/objects (older bags)      world/objects/<id>      the same, from the whole models
    /qarm/state                       world/robot/<geometry>  collision geometry, FK at RATE Hz
    /gp/grasp                         world/grasp             the chosen grasp
    /gp/plan_grasp(_set) replies      world/grasps/<request>  candidates coloured by quality
    /gp/plan_double_grasp replies     world/grasps/plan_double_grasp  the two hand-over grasps
    /gp/decompose replies             world/decomposition/<k> the components, on the object
    /gp/path                          world/path/{tool,base}  the planned path as line strips
    /imap/state                       imap/state              the supervisor's states (text log)
    /human/pose, /human/hand          world/human/<part>      the human receiver, its hand (human.py)
    /camera/*, /objmod/unseen         world/camera, world/unseen  captures, their cloud, unseen objects (camera.py)
"""
from __future__ import annotations

import numpy as np
import rerun as rr

from imap_core.friction import DEFAULT_FRICTION
from genom import convert
from imap_robots import joint_state

from .. import bagfile
from . import camera, grasps, human, robot
from .objects import Objects

TIMELINE = "bag_time"
RATE = 20.0                   # Hz of bag time: robot configurations kept at most
REQUEST, REPLY = 1, 2         # service_msgs/ServiceEventInfo: REQUEST_RECEIVED, RESPONSE_SENT
FLOOR = 0.01                  # m: the base's path just above the floor
TOPICS = ("/objmod/objects", "/objmod/poses", "/objmod/meshes", "/qarm/state", "/gp/grasp", "/gp/plan_grasp/_service_event",
          "/gp/plan_grasp_set/_service_event", "/gp/plan_double_grasp/_service_event",
          "/gp/decompose/_service_event", "/gp/path", "/imap/state", "/human/pose", "/human/hand", *camera.TOPICS)
PARTS = np.array([[70, 160, 230], [240, 150, 60], [120, 200, 90], [200, 90, 200], [230, 210, 70], [90, 210, 210]])


def stamps(times_ns) -> np.ndarray:
    """Log times (ns since the epoch) as rerun timestamps."""
    return np.asarray(times_ns, dtype=np.int64).astype("datetime64[ns]")


def downsample(times_ns, rate: float = RATE) -> np.ndarray:
    """Indices of the first sample in each 1/rate s of time, and of the last sample."""
    bins = (np.asarray(times_ns) - times_ns[0]) // int(1e9 / rate)
    return np.union1d(np.flatnonzero(np.r_[True, np.diff(bins) > 0]), [len(bins) - 1])


class Converter:
    def __init__(self, rec: rr.RecordingStream):
        self.rec = rec
        self.objects = Objects(rec)
        self.camera = camera.Camera(rec, lambda: self.now, TIMELINE, self.objects.root)
        self.robot, self.now = None, 0
        self.times, self.qs = [], []    # every /qarm/state: log time, full configuration
        self.mu = DEFAULT_FRICTION       # of the last grasp request
        self.decomposing = ""            # the object of the last decompose request
        self.handlers = {
            "/objmod/objects": lambda m: (self.objects.log(m, self.now), self.camera.label(m)),
            "/objmod/poses": lambda m: (self.objects.log(m, self.now, light=True), self.camera.label(m)),
            "/objmod/meshes": self.objects.log_meshes, "/qarm/state": self.state,
            "/gp/grasp": lambda g: grasps.log(rec, "world/grasp", [g], self.mu),
            "/gp/plan_grasp/_service_event": lambda e: self.grasp_event(e, "world/grasps/plan_grasp"),
            "/gp/plan_grasp_set/_service_event": lambda e: self.grasp_event(e, "world/grasps/plan_grasp_set"),
            "/gp/plan_double_grasp/_service_event": lambda e: self.grasp_event(e, "world/grasps/plan_double_grasp"),
            "/gp/decompose/_service_event": self.decomposition,
            "/gp/path": self.path, "/imap/state": self.supervisor,
            "/human/pose": lambda m: human.log_pose(rec, m), "/human/hand": lambda m: human.log_hand(rec, m),
            **self.camera.handlers,
        }

    def run(self, messages) -> None:
        """Log (topic, log time ns, message) in time order, then the robot's motion."""
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for topic, t, msg in messages:
            self.now = t
            self.rec.set_time(TIMELINE, timestamp=np.datetime64(t, "ns"))
            self.handlers[topic](msg)
        if self.qs:
            keep = downsample(self.times)
            qs = np.array(self.qs)[keep]
            robot.log(self.rec, self.robot, rr.TimeColumn(TIMELINE, timestamp=stamps(self.times)[keep]), qs)
            self.objects.follow(np.asarray(self.times)[keep], robot.frame_poses(self.robot, qs), TIMELINE)

    def state(self, msg) -> None:
        """A /qarm/state: the full configuration (missing joints from the previous one), kept."""
        self.robot = self.robot or robot.for_joints(msg.name)
        self.times.append(self.now)
        self.qs.append(convert.configuration(self.robot, msg, self.qs[-1] if self.qs else None))

    def grasp_event(self, event, root: str) -> None:
        """A grasp request sets the friction of the cones; its reply shows its grasps (a failed
        one clears them): plan_grasp's best, plan_grasp_set's ranked set, plan_double_grasp's two."""
        if event.info.event_type == REQUEST and event.request:
            self.mu = event.request[0].friction or DEFAULT_FRICTION
        elif event.info.event_type == REPLY and event.response:
            grasps.log(self.rec, root, grasps.of_reply(event.response[0]), self.mu)

    def decomposition(self, event) -> None:
        """A /gp/decompose reply: its components, each its own colour, where the object is (an
        ObjMod object) or at the origin (an inline mesh)."""
        if event.info.event_type == REQUEST and event.request:
            self.decomposing = event.request[0].object_id
        elif event.info.event_type == REPLY and event.response and event.response[0].success:
            self.rec.log("world/decomposition", rr.Clear(recursive=True))
            pose = self.objects.poses.get(self.decomposing, np.eye(4))
            self.rec.log("world/decomposition", rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))
            for k, part in enumerate(event.response[0].parts):
                v, f = convert.mesh_arrays(part)
                self.rec.log(f"world/decomposition/{k}", rr.Mesh3D(vertex_positions=v, triangle_indices=f,
                                                                    albedo_factor=(*PARTS[k % len(PARTS)], 200)))

    def path(self, msg, root: str = "world/path", colours=((60, 120, 240), (240, 180, 40))) -> None:
        """An untimed path: the tool's and the base's line strips (FK of each configuration, the
        joints it does not move as in the last /qarm/state)."""
        if not msg.points:
            self.rec.log(root, rr.Clear(recursive=True))
            return
        model = self.robot or robot.for_joints(msg.joint_names)
        idx = joint_state.indices(model, list(msg.joint_names))
        qs = np.tile(self.qs[-1] if self.qs else model.neutral(), (len(msg.points), 1))
        qs[:, idx] = [p.positions for p in msg.points]
        base = np.c_[qs[:, model.base_idx[:2]], np.full(len(qs), FLOOR)]
        tool = robot.frame_positions(model, qs)
        self.rec.log(f"{root}/tool", rr.LineStrips3D([tool], colors=colours[0]))
        self.rec.log(f"{root}/base", rr.LineStrips3D([base], colors=colours[1]))

    def supervisor(self, msg) -> None:
        """/imap/state: the machine's state, with the last operator called and its flag."""
        text, level = f"{msg.task or 'idle'}: {msg.state}", rr.TextLogLevel.INFO
        if msg.calls:
            c = msg.calls[-1]
            text += f"  (last {c.name} {c.request}: {'ok' if c.flag else c.exception} in {c.seconds:.2f} s)"
            level = rr.TextLogLevel.INFO if c.flag else rr.TextLogLevel.WARN
        self.rec.log("imap/state", rr.TextLog(text, level=level))


def read(bag: str) -> list:
    """The messages of TOPICS in the bag, decoded (OSError, ValueError if it cannot be read)."""
    return list(bagfile.read(bag, TOPICS))
