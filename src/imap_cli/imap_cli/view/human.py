"""The human receiver in rerun (thesis 2.4, 3.7.1): its body where /human/pose puts it, and its hand
(human_hand's palm and open fingers) at /human/hand's grasp frame."""
from __future__ import annotations

import numpy as np
import rerun as rr

from genom import convert
from imap_robots.bodies import shape_mesh
from imap_robots.human import Human
from imap_robots.human_hand import HumanHand

COLOUR = (230, 190, 160)


def _log(rec: rr.RecordingStream, path: str, vertices, faces, pose) -> None:
    rec.log(path, rr.Mesh3D(vertex_positions=vertices, triangle_indices=faces, albedo_factor=COLOUR),
            rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))


def log_pose(rec: rr.RecordingStream, msg) -> None:
    p, q = msg.pose.position, msg.pose.orientation
    for name, v, f, pose in Human((p.x, p.y, 2 * np.arctan2(q.z, q.w))).body_meshes():
        _log(rec, f"world/human/{name.split(':')[-1]}", v, f, pose)


def log_hand(rec: rr.RecordingStream, msg) -> None:
    hand = HumanHand()
    poses = convert.pose_matrix(msg.pose) @ hand.placements(hand.open_fingers())
    for k, (shape, pose) in enumerate(zip(hand.shapes, poses)):
        _log(rec, f"world/human/hand/{k}", *shape_mesh(shape), pose)
