"""Contact points of the Jido gripper: two fingers, three semi-spherical fingertips (Alg. 9).

In a grasp frame (X closing, Z approach, the grasp plane X-Y), finger A carries two fingertips at
y = +-R/2 and closes along -X, finger B one fingertip at y = 0 closing along +X. Each fingertip's
path is a ray from the open position towards the object; its first hit is the contact point P_i
and P'_i = P_i + R_f n_i the fingertip centre on the offset surface. The frame is then relocated
(eq. 3.7-3.8): X along the line from P'_3 to the middle of P'_1 P'_2, Y along P'_1 - P'_2, and the
origin midway (the thesis' new origin). All candidates at once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imap_robots import params as P

R_F = P.GRIPPER3_TIP_RADIUS
R = P.GRIPPER3_TIP_SPACING
OPEN = P.GRIPPER3_STROKE[1]
SPACING_TOL = 0.3 * R   # |P'_1 - P'_2| may differ from R by this much (finger A is rigid)
MAX_RELOCATION = np.radians(30)


@dataclass
class Contacts:
    """Candidate grasps as arrays: N frames, 3 contacts each."""

    frames: np.ndarray       # (N, 4, 4) relocated grasp frames (object frame)
    points: np.ndarray       # (N, 3, 3) contact points
    normals: np.ndarray      # (N, 3, 3) inward unit normals
    faces: np.ndarray        # (N, 3) mesh triangles touched
    fingers: np.ndarray      # (N, k) finger joint values at contact
    valid: np.ndarray        # (N,) every contact found and within the end effector's reach

    def take(self, mask):
        return Contacts(self.frames[mask], self.points[mask], self.normals[mask], self.faces[mask],
                        self.fingers[mask], self.valid[mask])


def contacts(caster, frames: np.ndarray) -> Contacts:
    n = len(frames)
    rot, org = frames[:, :3, :3], frames[:, :3, 3]
    x, y = rot[:, :, 0], rot[:, :, 1]
    start = OPEN + R_F
    origins = np.concatenate([org + start * x + R / 2 * y,      # finger A, tip 1
                              org + start * x - R / 2 * y,      # finger A, tip 2
                              org - start * x])                 # finger B
    dirs = np.concatenate([-x, -x, x])
    hit, pts, faces, dist = caster.first(origins, dirs)
    hit = hit.reshape(3, n).T
    pts = pts.reshape(3, n, 3).transpose(1, 0, 2)
    faces = faces.reshape(3, n).T
    valid = hit.all(1)
    normals = np.zeros((n, 3, 3))
    normals[valid] = caster.normals[faces[valid]]
    # an entry hit faces the ray: a ray starting inside the object (too wide) hits from within
    facing = np.einsum("nkj,knj->nk", normals, dirs.reshape(3, n, 3)) < 0
    valid &= facing.all(1)
    tips = pts + R_F * normals
    mid = (tips[:, 0] + tips[:, 1]) / 2
    axis = mid - tips[:, 2]
    width = np.linalg.norm(axis, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        new_x = axis / width[:, None]
        across = tips[:, 0] - tips[:, 1]
        across -= np.einsum("ij,ij->i", across, new_x)[:, None] * new_x
        spacing = np.linalg.norm(tips[:, 0] - tips[:, 1], axis=1)
        new_y = across / np.linalg.norm(across, axis=1)[:, None]
    new_z = np.cross(new_x, new_y)
    half = width / 2
    valid &= np.abs(spacing - R) < SPACING_TOL
    valid &= (half >= P.GRIPPER3_STROKE[0]) & (half <= OPEN)
    valid &= np.einsum("ij,ij->i", np.nan_to_num(new_z), rot[:, :, 2]) > np.cos(MAX_RELOCATION)
    out = np.repeat(np.eye(4)[None], n, 0)
    out[:, :3, 0], out[:, :3, 1], out[:, :3, 2] = new_x, new_y, new_z
    out[:, :3, 3] = (mid + tips[:, 2]) / 2
    fingers = np.stack([half, half], 1)
    return Contacts(out, pts, -normals, np.where(hit, faces, -1), fingers, valid)
