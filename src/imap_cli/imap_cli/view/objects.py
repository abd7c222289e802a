"""ObjMod's objects in rerun: each model's mesh (logged when it appears or changes), its pose at
every /objmod/objects message, and a clear when it leaves the world model. A held object (the
poster's `attached`, with its pose in the tool frame) also follows the tool at every recorded
robot configuration, between ObjMod's updates."""
from __future__ import annotations

import numpy as np
import rerun as rr
import trimesh

from genom import convert

FIXED = (190, 170, 140, 110)     # furniture and walls: see-through
MOVABLE = (230, 120, 30, 255)


class Objects:
    def __init__(self, rec: rr.RecordingStream, root: str = "world/objects"):
        self.rec, self.root = rec, root
        self.shown: dict[str, tuple] = {}   # id -> (source, vertices, triangles) of its logged mesh
        self.held: list[tuple[int, dict]] = []   # (log time, {id: pose in the tool frame}) per message
        self.poses: dict[str, np.ndarray] = {}   # id -> its latest pose

    def log(self, msg, t: int) -> None:
        """One imap_interfaces/Objects message, at the recording's current time `t` (ns)."""
        self.held.append((t, {o.id: convert.pose_matrix(o.pose_in_tool) for o in msg.objects if o.attached}))
        for o in msg.objects:
            path, key = f"{self.root}/{o.id}", (o.source, len(o.mesh.vertices), len(o.mesh.triangles))
            if self.shown.get(o.id) != key:
                mesh = trimesh.Trimesh(*convert.mesh_arrays(o.mesh), process=False)
                self.rec.log(path, rr.Mesh3D(vertex_positions=mesh.vertices, triangle_indices=mesh.faces,
                                             vertex_normals=mesh.vertex_normals,
                                             albedo_factor=FIXED if o.fixed else MOVABLE))
                self.shown[o.id] = key
            m = self.poses[o.id] = convert.pose_matrix(o.pose)
            self.rec.log(path, rr.Transform3D(translation=m[:3, 3], mat3x3=m[:3, :3]))
        for gone in self.shown.keys() - {o.id for o in msg.objects}:
            self.rec.log(f"{self.root}/{gone}", rr.Clear(recursive=True))
            del self.shown[gone]

    def follow(self, times, tools, timeline: str) -> None:
        """Held objects at the robot's configurations: `tools` (N, 4, 4) the tool frame in the
        world at log times `times` (ns); each object held by the last message before then."""
        if not self.held:
            return
        times = np.asarray(times, dtype=np.int64)
        latest = np.searchsorted([t for t, _ in self.held], times, side="right") - 1
        for id in {i for _, held in self.held for i in held}:
            rows = [k for k, m in enumerate(latest) if m >= 0 and id in self.held[m][1]]
            if not rows:
                continue
            poses = np.array([tools[k] @ self.held[latest[k]][1][id] for k in rows])
            self.rec.send_columns(f"{self.root}/{id}",
                                  indexes=[rr.TimeColumn(timeline, timestamp=times[rows].astype("datetime64[ns]"))],
                                  columns=rr.Transform3D.columns(translation=poses[:, :3, 3], mat3x3=poses[:, :3, :3]))
