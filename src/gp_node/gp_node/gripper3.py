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
origin midway (the thesis' new origin).

The relocated hand is not where the first sweep's fingertips were: finger A is rigid, its tips
R apart, so when P'_1 and P'_2 lie at another spacing the hand placed at the new frame has a tip
inside the object and the other off it (~3 mm either way on YCB objects; on the mug ~95% of the
force-closure candidates then failed the collision check, most by a fingertip). So the frame is
relocated RELOCATIONS times (each after a sweep from the last frame), and then the hand closes at
it as it will: each finger stops at its first touching tip, finger A's other tip must then be
within GAP of the surface (the rubber pad's compression under the squeeze: bench/hold.py's Hertz
pad, 1.6 mm at 15 N) and no tip may start inside the object, else the candidate is dropped; the
frame slides along its X so that both fingers close by the same stroke (the fingertips stay where
they touched). The contacts, normals and finger values are those of that closing: the hand model
at the returned frame and finger values touches at the returned contacts. All candidates at once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from imap_core.vector import cross
from imap_robots import params as P

R_F = P.GRIPPER3_TIP_RADIUS
R = P.GRIPPER3_TIP_SPACING
OPEN = P.GRIPPER3_STROKE[1]
SPACING_TOL = 0.3 * R   # |P'_1 - P'_2| may differ from R by this much (finger A is rigid)
MAX_RELOCATION = np.radians(30)
RELOCATIONS = 2     # relocations (each after a sweep) before the hand's own closing
GAP = 0.0015      # m: finger A's second tip at most this far from the surface when the first touches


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


def _close(caster, frames):
    """Sweep the three fingertips of the hand at `frames` (N, 4, 4) from the open position:
    (hit (N, 3), contact points, sphere centres at contact, faces, travel of each centre (N, 3),
    closing directions (3, N, 3))."""
    n = len(frames)
    rot, org = frames[:, :3, :3], frames[:, :3, 3]
    x, y, z = rot[:, :, 0], rot[:, :, 1], rot[:, :, 2]
    start = OPEN + R_F
    origins = np.concatenate([org + start * x + R / 2 * y,      # finger A, tip 1
                              org + start * x - R / 2 * y,      # finger A, tip 2
                              org - start * x])                 # finger B
    dirs = np.concatenate([-x, -x, x])
    hit, pts, centres, faces = sweep(caster, origins, dirs, np.tile(y, (3, 1)), np.tile(z, (3, 1)))
    travel = np.einsum("ij,ij->i", centres - origins, dirs)
    hit = hit.reshape(3, n).T
    valid = hit.copy()
    # a sweep starting inside the object (too wide for the opening) meets a facet from within
    dirs = dirs.reshape(3, n, 3)
    faces = faces.reshape(3, n).T
    facing = np.zeros((n, 3), dtype=bool)
    rows = hit.all(1)
    facing[rows] = np.einsum("nkj,knj->nk", caster.normals[faces[rows]], dirs[:, rows]) < 0
    valid &= facing
    return (valid, pts.reshape(3, n, 3).transpose(1, 0, 2), centres.reshape(3, n, 3).transpose(1, 0, 2),
            np.where(hit, faces, -1), np.where(hit, travel.reshape(3, n).T, np.inf), dirs)


def _relocated(frames, tips, valid):
    """Eq. 3.7-3.8: the frames moved onto the sphere centres `tips` (N, 3, 3) of a sweep: Y along
    P'_1 - P'_2, X across it towards finger A from P'_3, the origin midway; and the validity
    (finger A's spacing, the turn of Z) updated."""
    n = len(frames)
    with np.errstate(invalid="ignore", divide="ignore"):
        mid = (tips[:, 0] + tips[:, 1]) / 2
        across = tips[:, 0] - tips[:, 1]
        spacing = np.linalg.norm(across, axis=1)
        new_y = across / spacing[:, None]
        axis = mid - tips[:, 2]
        axis -= np.einsum("ij,ij->i", axis, new_y)[:, None] * new_y
        new_x = axis / np.linalg.norm(axis, axis=1)[:, None]
    new_z = cross(new_x, new_y)
    valid = valid & (np.abs(spacing - R) < SPACING_TOL)
    valid &= np.einsum("ij,ij->i", np.nan_to_num(new_z), frames[:, :3, 2]) > np.cos(MAX_RELOCATION)
    out = np.repeat(np.eye(4)[None], n, 0)
    out[:, :3, 0], out[:, :3, 1], out[:, :3, 2] = np.nan_to_num(new_x), np.nan_to_num(new_y), np.nan_to_num(new_z)
    out[:, :3, 3] = np.nan_to_num((mid + tips[:, 2]) / 2)
    out[~valid] = frames[~valid]                      # (dropped: any proper frame for the next sweep)
    return out, valid


def contacts(caster, frames: np.ndarray) -> Contacts:
    hit, _, tips, _, _, _ = _close(caster, frames)
    out, valid = _relocated(frames, tips, hit.all(1))
    for _ in range(RELOCATIONS - 1):                # (the candidates still valid only)
        k = np.flatnonzero(valid)
        hit, _, tips, _, _, _ = _close(caster, out[k])
        out[k], valid[k] = _relocated(out[k], tips, hit.all(1))
    k = np.flatnonzero(valid)
    hit, pts, _, faces, travel, _ = _close(caster, out[k])         # the hand closing at the new frame
    travel = np.where(hit, travel, OPEN + R_F)                     # (a miss: dropped below)
    a = np.minimum(travel[:, 0], travel[:, 1])                     # finger A stops at its first tip
    ok = hit.all(1) & (np.abs(travel[:, 0] - travel[:, 1]) <= GAP) & (travel >= 0).all(1)
    stroke = OPEN + R_F - np.stack([a, travel[:, 2]], 1)           # each finger's centre from the origin
    half = stroke.mean(1)
    valid[k] = ok & (half >= P.GRIPPER3_STROKE[0]) & (half <= OPEN)
    out[k, :3, 3] += ((stroke[:, 0] - stroke[:, 1]) / 2)[:, None] * out[k, :3, 0]
    n = len(frames)
    points, normals, touched, fingers = np.zeros((n, 3, 3)), np.zeros((n, 3, 3)), np.full((n, 3), -1), np.zeros((n, 2))
    points[k], touched[k], fingers[k] = pts, faces, np.stack([half, half], 1)
    normals[k] = np.where(hit[..., None], caster.normals[np.maximum(faces, 0)], 0.0)  # outward facet normals
    return Contacts(out, points, -normals, touched, fingers, valid)
