"""ObjMod's objects in rerun: each model's mesh (logged when it appears or changes), its pose at
every poster message, and a clear when it leaves the world model. A held object (the poster's
`attached`, with its pose in the tool frame) also follows the tool at every recorded robot
configuration, between ObjMod's updates. The posters: /objmod/poses (no meshes) with each mesh
from /objmod/meshes by (id, revision), or, in older bags, /objmod/objects (whole models)."""
from __future__ import annotations

import numpy as np
import rerun as rr
import trimesh

from genom import convert

FIXED = (190, 170, 140, 110)     # furniture and walls: see-through
MOVABLE = (230, 120, 30, 255)


def _carries_mesh(o) -> bool:
    return convert.has_flat_mesh(o) or len(o.mesh.triangles) > 0


class Objects:
    def __init__(self, rec: rr.RecordingStream, root: str = "world/objects"):
        self.rec, self.root = rec, root
        self.meshes: dict[tuple, tuple] = {}   # (id, revision or source and size) -> (vertices, triangles)
        self.shown: dict[str, tuple] = {}   # id -> the key of its logged mesh
        self.held: list[tuple[int, dict]] = []   # (log time, {id: pose in the tool frame}) per message
        self.poses: dict[str, np.ndarray] = {}   # id -> its latest pose
        self.fixed: dict[str, bool] = {}
        self.current: dict[str, tuple] = {}   # id -> the mesh key the last poses message gave it
        self.light = False   # /objmod/poses seen: /objmod/objects is then the same world again

    @staticmethod
    def _key(o) -> tuple:
        return (o.id, o.revision) if o.revision else (o.id, o.source, len(o.mesh.vertices) + len(o.vertices))

    def log_meshes(self, msg) -> None:
        """An /objmod/meshes message: the meshes by (id, revision); those of shown objects logged."""
        for o in msg.objects:
            self.meshes[self._key(o)] = convert.mesh_of(o)
            if self.current.get(o.id) == self._key(o):
                self._mesh(o.id, self._key(o))

    def log(self, msg, t: int, light: bool = False) -> None:
        """An /objmod/poses (`light`) or /objmod/objects message at the recording's time `t` (ns)."""
        self.light |= light
        if self.light and not light:
            return
        self.held.append((t, {o.id: convert.pose_matrix(o.pose_in_tool) for o in msg.objects if o.attached}))
        for o in msg.objects:
            key = self._key(o)
            if _carries_mesh(o):
                self.meshes.setdefault(key, convert.mesh_of(o))
            self.fixed[o.id], self.current[o.id] = o.fixed, key
            self._mesh(o.id, key)
            m = self.poses[o.id] = convert.pose_matrix(o.pose)
            self.rec.log(f"{self.root}/{o.id}", rr.Transform3D(translation=m[:3, 3], mat3x3=m[:3, :3]))
        for gone in self.poses.keys() - {o.id for o in msg.objects}:
            self.rec.log(f"{self.root}/{gone}", rr.Clear(recursive=True))
            del self.poses[gone]
            self.shown.pop(gone, None)
            self.current.pop(gone, None)

    def _mesh(self, id: str, key: tuple) -> None:
        if self.shown.get(id) == key or key not in self.meshes:
            return
        mesh = trimesh.Trimesh(*self.meshes[key], process=False)
        self.rec.log(f"{self.root}/{id}", rr.Mesh3D(vertex_positions=mesh.vertices, triangle_indices=mesh.faces,
                                                    vertex_normals=mesh.vertex_normals,
                                                    albedo_factor=FIXED if self.fixed.get(id) else MOVABLE))
        self.shown[id] = key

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
