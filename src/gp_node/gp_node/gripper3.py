"""Contact points of the Jido gripper: two fingers, three semi-spherical fingertips (Alg. 9).

In a grasp frame (X closing, Z approach, the grasp plane X-Y), finger A carries two fingertips at
y = +-R/2 and closes along -X, finger B one fingertip at y = 0 closing along +X. Each fingertip is
a sphere of radius R_f swept from the open position towards the object; where it first touches is
the contact point P_i, and its centre then, P'_i, lies on the surface offset by R_f (the thesis'
offset facets). The sweep is cast as a bundle of rays across the sphere's section: a ray at
distance d from the centre line hitting at t puts the centre at t - sqrt(R_f^2 - d^2); the
earliest one wins, so edges and corners are met as a real fingertip meets them. The contact
point P_i is that ray's hit on the surface and the contact normal is the normal of the facet it
hits (not interpolated: exact on the flat faces of boxes and cylinders, within the facet's angular
size of the true normal on a faceted curved surface); the direction P'_i - P_i of the winning ray
is one of the bundle's seven, not the surface's. The frame is then relocated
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


BUNDLE = 6          # rays around the centre ray of each fingertip sweep
BUNDLE_RADIUS = 0.75  # their distance from the centre line, x R_f


def sweep(caster, origins, dirs, side_a, side_b):
    """First touch of spheres of radius R_F moving from `origins` along unit `dirs` (M rays).

    side_a, side_b: unit vectors spanning the plane across the motion. Returns (hit, contact
    points, sphere centres at contact, faces)."""
    m = len(origins)
    phi = 2 * np.pi * np.arange(BUNDLE) / BUNDLE
    lateral = [np.zeros((m, 3))] + [BUNDLE_RADIUS * R_F * (np.cos(a) * side_a + np.sin(a) * side_b)
                                    for a in phi]
    back = np.array([0.0] + [np.sqrt(1 - BUNDLE_RADIUS**2) * R_F] * BUNDLE)
    back[0] = R_F
    k = len(lateral)
    hit, pts, faces, dist = caster.first(np.concatenate([origins + d for d in lateral]),
                                         np.tile(dirs, (k, 1)))
    hit, pts = hit.reshape(k, m), pts.reshape(k, m, 3)
    faces, dist = faces.reshape(k, m), dist.reshape(k, m)
    travel = np.where(hit, dist - back[:, None], np.inf)
    best = travel.argmin(0)
    cols = np.arange(m)
    ok = np.isfinite(travel[best, cols])
    centres = origins + np.where(ok, travel[best, cols], 0.0)[:, None] * dirs
    return ok, pts[best, cols], centres, faces[best, cols]


def contacts(caster, frames: np.ndarray) -> Contacts:
    n = len(frames)
    rot, org = frames[:, :3, :3], frames[:, :3, 3]
    x, y, z = rot[:, :, 0], rot[:, :, 1], rot[:, :, 2]
    start = OPEN + R_F
    origins = np.concatenate([org + start * x + R / 2 * y,      # finger A, tip 1
                              org + start * x - R / 2 * y,      # finger A, tip 2
                              org - start * x])                 # finger B
    dirs = np.concatenate([-x, -x, x])
    hit, pts, centres, faces = sweep(caster, origins, dirs, np.tile(y, (3, 1)), np.tile(z, (3, 1)))
    hit = hit.reshape(3, n).T
    pts = pts.reshape(3, n, 3).transpose(1, 0, 2)
    tips = centres.reshape(3, n, 3).transpose(1, 0, 2)
    faces = faces.reshape(3, n).T
    valid = hit.all(1)
    # a sweep starting inside the object (too wide for the opening) meets a facet from within
    facing = np.zeros((n, 3), dtype=bool)
    facing[valid] = np.einsum("nkj,knj->nk", caster.normals[faces[valid]],
                              dirs.reshape(3, n, 3)[:, valid]) < 0
    valid &= facing.all(1)
    normals = np.where(hit[..., None], caster.normals[np.maximum(faces, 0)], 0.0)  # outward facet normals
    with np.errstate(invalid="ignore", divide="ignore"):
        mid = (tips[:, 0] + tips[:, 1]) / 2
        axis = mid - tips[:, 2]
        width = np.linalg.norm(axis, axis=1)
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
    return Contacts(out, pts, -np.nan_to_num(normals), np.where(hit, faces, -1), fingers, valid)
