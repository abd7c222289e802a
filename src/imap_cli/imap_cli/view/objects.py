"""ObjMod's objects in rerun: each model's mesh (logged when it appears or changes), its pose at
every /objmod/objects message (a held object follows the hand as ObjMod recorded it), and a clear
when it leaves the world model."""
from __future__ import annotations

import rerun as rr
import trimesh

from imap_robots import mesh_msg

FIXED = (190, 170, 140, 110)     # furniture and walls: see-through
MOVABLE = (230, 120, 30, 255)


class Objects:
    def __init__(self, rec: rr.RecordingStream, root: str = "world/objects"):
        self.rec, self.root = rec, root
        self.shown: dict[str, tuple] = {}   # id -> (source, vertices, triangles) of its logged mesh

    def log(self, msg) -> None:
        """One imap_interfaces/Objects message, at the recording's current time."""
        for o in msg.objects:
            path, key = f"{self.root}/{o.id}", (o.source, len(o.mesh.vertices), len(o.mesh.triangles))
            if self.shown.get(o.id) != key:
                mesh = trimesh.Trimesh(*mesh_msg.to_arrays(o.mesh), process=False)
                self.rec.log(path, rr.Mesh3D(vertex_positions=mesh.vertices, triangle_indices=mesh.faces,
                                             vertex_normals=mesh.vertex_normals,
                                             albedo_factor=FIXED if o.fixed else MOVABLE))
                self.shown[o.id] = key
            m = mesh_msg.pose_matrix(o.pose)
            self.rec.log(path, rr.Transform3D(translation=m[:3, 3], mat3x3=m[:3, :3]))
        for gone in self.shown.keys() - {o.id for o in msg.objects}:
            self.rec.log(f"{self.root}/{gone}", rr.Clear(recursive=True))
            del self.shown[gone]
