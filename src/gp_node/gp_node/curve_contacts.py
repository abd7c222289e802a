"""Where a finger closing along its trajectory first meets the object (thesis 3.3.1, eq. 3.9-3.11,
and 3.7.1, eq. 3.19): the trajectories of points on its links are sampled, each chord between two
samples cast as a ray on the mesh; the first chord hit gives the contact, and the joint value there
is interpolated on that chord (P = P_1 + mu (P_2 - P_1), linear in mu: the one unknown of eq. 3.11 /
3.19 on the chord). All candidate frames, fingers and link points at once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Touch:
    points: np.ndarray     # (N, F, 3) contact points (object frame)
    faces: np.ndarray      # (N, F) mesh triangles touched (-1: none)
    joint: np.ndarray      # (N, F) joint value at the contact (NaN: none)
    valid: np.ndarray      # (N,) every finger touches, none starting inside the object


def first_touch(caster, frames: np.ndarray, curves: np.ndarray, values: np.ndarray) -> Touch:
    """frames (N, 4, 4) hand frames in the object frame; curves (F, P, S, 3): the S samples of the
    trajectories of P points of each of F fingers in the hand frame, at joint values `values` (S,)."""
    n, (fingers, points, samples, _) = len(frames), curves.shape
    world = np.einsum("nij,fpsj->nfpsi", frames[:, :3, :3], curves) + frames[:, None, None, None, :3, 3]
    start, chord = world[..., :-1, :], np.diff(world, axis=-2)
    length = np.linalg.norm(chord, axis=-1)
    hit, pts, faces, dist = caster.first(start.reshape(-1, 3), (chord / length[..., None]).reshape(-1, 3))
    shape = start.shape[:-1]                                                    # (N, F, P, S-1)
    hit = (hit & (dist <= length.reshape(-1))).reshape(shape)
    pts, faces, mu = pts.reshape(shape + (3,)), faces.reshape(shape), (dist.reshape(shape) / length)
    # a chord meeting a facet from behind started inside the object: that link point was in it already
    entering = np.einsum("...j,...j->...", caster.normals[np.maximum(faces, 0)], chord) < 0
    when = np.where(hit, np.arange(samples - 1) + mu, np.inf)                   # chord index + mu
    touch = np.where(entering, when, np.inf).min(3)                             # (N, F, P)
    inside = (np.where(entering, np.inf, when).min(3) < touch).any((1, 2))
    point = touch.argmin(2)                                                     # the link point touching first
    t = np.take_along_axis(touch, point[..., None], 2)[..., 0]                  # (N, F)
    found = np.isfinite(t)
    k = np.where(found, np.floor(t), 0).astype(int)
    pick = (np.arange(n)[:, None], np.arange(fingers)[None], point, k)
    joint = np.where(found, np.interp(np.where(found, t, 0.0), np.arange(samples), values), np.nan)
    valid = found.all(1) & (t > 1e-3).all(1) & ~inside       # t = 0: touching at the open position
    return Touch(pts[pick], np.where(found, faces[pick], -1), joint, valid)
