"""Grasp frames (thesis Alg. 8): on each of the six inertial axis directions, at the mass centre
first, then displaced along the principal axes, tilted by small angles about the frame's X and Y,
and turned about its Z (the axis). Returned as (N, 4, 4) in the object frame, mass centre first.
"""
from __future__ import annotations

import itertools

import numpy as np

from .inertia import Inertia, six_axes


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def grasp_frames(inertia: Inertia, extents, displacements: int = 2, tilt: float = np.radians(10),
                 tilts: int = 1, spins: int = 4) -> np.ndarray:
    """Candidate grasp frames. `extents` are the object's sizes along its principal axes."""
    extents = np.asarray(extents, dtype=float)
    offsets = [np.zeros(3)]
    for k in range(1, displacements + 1):
        for axis in range(3):
            step = extents[axis] / (2 * (displacements + 1))
            for sign in (1, -1):
                offsets.append(sign * k * step * inertia.axes[:, axis])
    angles = [0.0] + [s * k * tilt for k in range(1, tilts + 1) for s in (1, -1)]
    tilt_rots = [_rot(0, ax) @ _rot(1, ay) for ax, ay in itertools.product(angles, angles)]
    tilt_rots.sort(key=lambda r: np.arccos(np.clip(r[2, 2], -1, 1)))  # least tilted first
    spin_rots = [_rot(2, 2 * np.pi * k / spins) for k in range(spins)]
    base = six_axes(inertia.axes)
    rots = np.einsum("aij,sjk,tkl->astil", base, np.array(spin_rots), np.array(tilt_rots))
    rots = rots.reshape(-1, 3, 3)
    n_rot, n_off = len(rots), len(offsets)
    frames = np.repeat(np.eye(4)[None], n_rot * n_off, 0)
    frames[:, :3, :3] = np.tile(rots, (n_off, 1, 1))
    frames[:, :3, 3] = inertia.center + np.repeat(np.array(offsets), n_rot, 0)
    return frames
