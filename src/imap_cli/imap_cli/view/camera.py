"""The wrist camera's captures in rerun (thesis 5.2.3, camera_node), and the objects it models:

    /camera/depth, /camera/info, /camera/pose  world/camera/sensor        a Pinhole at the capture's pose
                                               world/camera/sensor/depth  its DepthImage (metres, 0: no return)
                                               world/camera/cloud/<k>     capture k's points in the world
                                               world/camera/views         every capture so far (its optical axis)
    /objmod/unseen                             world/unseen/<id>          the unmodelled objects, ghosted
    /objmod/poses (source "views:<n>")         world/objects/<id>/reconstructed  a label on the model

A capture is the depth image, info and pose sharing one header stamp (the camera writes them in
turn); it is shown at its depth image's log time. The cloud keeps every capture (the views fused so
far), at most POINTS points each, one colour per capture.
"""
from __future__ import annotations

import numpy as np
import rerun as rr

from camera_node.depth import points
from camera_node.node import depth_of, intrinsics_of
from genom import convert

TOPICS = ("/camera/depth", "/camera/info", "/camera/pose", "/objmod/unseen")
POINTS = 4000                # per capture in the cloud
PENDING = 4                  # captures waiting for their last message, at most
GHOST = (170, 170, 170, 70)  # unseen objects: translucent grey
AXIS = 0.1                   # m: the optical axis drawn at each capture
VIEWS = np.array([[230, 60, 60], [60, 160, 230], [90, 200, 90], [240, 180, 40], [170, 90, 220], [40, 200, 190],
                  [240, 120, 180], [140, 140, 60]])


def _stamp(msg) -> tuple[int, int]:
    return msg.header.stamp.sec, msg.header.stamp.nanosec


class Camera:
    def __init__(self, rec: rr.RecordingStream, clock, timeline: str, objects: str = "world/objects"):
        """`clock()`: the log time (ns) of the message being handled, on `timeline`; `objects`: the
        models' root (objects.Objects)."""
        self.rec, self.clock, self.timeline, self.objects = rec, clock, timeline, objects
        self.pending: dict[tuple, dict] = {}   # header stamp -> {"depth": (t, msg), "info": msg, "pose": msg}
        self.info = None                        # the latest CameraInfo
        self.views: list[np.ndarray] = []       # every capture's pose
        self.unseen: dict[str, tuple] = {}      # id -> (source, vertex count) of its logged mesh
        self.labelled: dict[str, str] = {}      # id -> the source its label shows (models from views)
        self.handlers = {"/camera/depth": lambda m: self._part("depth", m, (self.clock(), m)),
                         "/camera/info": self._info, "/camera/pose": lambda m: self._part("pose", m, m),
                         "/objmod/unseen": self.log_unseen}

    def _info(self, msg) -> None:
        self.info = msg
        self._part("info", msg, msg)

    def _part(self, kind: str, msg, value) -> None:
        stamp = _stamp(msg)
        parts = self.pending.setdefault(stamp, {})
        parts[kind] = value
        if "depth" in parts and "pose" in parts and (parts.get("info") or self.info):
            del self.pending[stamp]
            self.capture(*parts["depth"], parts.get("info") or self.info, parts["pose"])
        for old in sorted(self.pending)[:-PENDING]:   # never completed (the bag ends between them)
            del self.pending[old]

    def capture(self, t: int, depth_msg, info, pose_msg) -> None:
        """One capture at log time `t`: the camera, its depth image and its points."""
        depth, k, pose = depth_of(depth_msg), intrinsics_of(info), convert.pose_matrix(pose_msg.pose)
        if depth.shape != (k.height, k.width):
            return                                  # an info of another image size
        self.views.append(pose)
        colour = VIEWS[(len(self.views) - 1) % len(VIEWS)]
        self.rec.set_time(self.timeline, timestamp=np.datetime64(t, "ns"))
        self.rec.log("world/camera/sensor", rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]),
                     rr.Pinhole(image_from_camera=k.K, resolution=[k.width, k.height],
                                camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=AXIS, color=colour))
        self.rec.log("world/camera/sensor/depth", rr.DepthImage(np.nan_to_num(depth, nan=0.0).astype(np.float32),
                                                               meter=1.0))
        p = points(depth, k, pose)
        p = p[::max(1, -(-len(p) // POINTS))]   # every n-th: at most POINTS
        self.rec.log(f"world/camera/cloud/{len(self.views)}", rr.Points3D(p, colors=colour, radii=0.002))
        views = np.array(self.views)
        self.rec.log("world/camera/views", rr.Arrows3D(origins=views[:, :3, 3], vectors=AXIS * views[:, :3, 2],
                                                       colors=VIEWS[np.arange(len(views)) % len(VIEWS)]))
        self.rec.set_time(self.timeline, timestamp=np.datetime64(self.clock(), "ns"))   # back to the message's

    def log_unseen(self, msg) -> None:
        """/objmod/unseen: each object's mesh (once) and pose; cleared once it is no longer unseen."""
        for o in msg.objects:
            v, f = convert.mesh_of(o)
            m = convert.pose_matrix(o.pose)
            if self.unseen.get(o.id) != (o.source, len(v)):
                self.rec.log(f"world/unseen/{o.id}", rr.Mesh3D(vertex_positions=v, triangle_indices=f,
                                                               albedo_factor=GHOST))
                self.unseen[o.id] = (o.source, len(v))
            self.rec.log(f"world/unseen/{o.id}", rr.Transform3D(translation=m[:3, 3], mat3x3=m[:3, :3]))
        for gone in self.unseen.keys() - {o.id for o in msg.objects}:
            self.rec.log(f"world/unseen/{gone}", rr.Clear(recursive=True))
            del self.unseen[gone]

    def label(self, msg) -> None:
        """An ObjMod poster (poses or objects): a label at the mass centre of each model built from
        views (source "views:<n>"), logged when it appears or its source changes."""
        for o in msg.objects:
            path = f"{self.objects}/{o.id}/reconstructed"
            if o.source.startswith("views:") and self.labelled.get(o.id) != o.source:
                c = o.center_of_mass
                self.rec.log(path, rr.Points3D([[c.x, c.y, c.z]], labels=[f"{o.id}: reconstructed ({o.source})"],
                                               radii=0.004, colors=(255, 255, 255)))
                self.labelled[o.id] = o.source
            elif not o.source.startswith("views:") and self.labelled.pop(o.id, None):
                self.rec.log(path, rr.Clear(recursive=False))
        for gone in self.labelled.keys() - {o.id for o in msg.objects}:   # Objects clears its entity
            del self.labelled[gone]
