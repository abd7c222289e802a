"""Grasp frames (thesis Alg. 8): on each of the six inertial axis directions, at the mass centre
first, then displaced along the principal axes, tilted by small angles about the frame's X and Y,
and turned about its Z (the axis). Returned as (N, 4, 4) in the object frame, mass centre first.
"""
from __future__ import annotations

import itertools

import numpy as np

from imap_core.inertia import Inertia, six_axes


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _turns(angles: np.ndarray) -> np.ndarray:
    """(N, 3, 3) Rx(a) Ry(b) Rz(c) for angles (N, 3): scipy's from_euler("XYZ"), without its
    per-call cost (~10 ms for a plan's frames)."""
    (ca, cb, cc), (sa, sb, sc) = np.cos(angles).T, np.sin(angles).T
    return np.stack([np.stack([cb * cc, -cb * sc, sb], -1),
                     np.stack([ca * sc + sa * sb * cc, ca * cc - sa * sb * sc, -sa * cb], -1),
                     np.stack([sa * sc - ca * sb * cc, sa * cc + ca * sb * sc, ca * cb], -1)], 1)


def perturbed(frames: np.ndarray, rng, step, spin: float, tilt: float) -> np.ndarray:
    """The frames turned about their Z by up to +-spin, about their X and Y by up to +-tilt and
    moved by up to +-step (3,) along the object's principal axes `step` columns (uniform draws of
    `rng`): the random part of Alg. 8, so that each seed explores other frames around the grid.
    rng None: the frames unchanged."""
    if rng is None:
        return frames
    n = len(frames)
    a = rng.uniform(-1, 1, (n, 3)) * np.array([tilt, tilt, spin])
    turn = _turns(a)                                                 # Rx Ry Rz
    out = frames.copy()
    out[:, :3, :3] = frames[:, :3, :3] @ turn
    out[:, :3, 3] += rng.uniform(-1, 1, (n, 3)) @ np.asarray(step).T
    return out


def grasp_frames(inertia: Inertia, extents, displacements: int = 2, tilt: float = np.radians(10),
                 tilts: int = 1, spins: int = 4, rng=None) -> np.ndarray:
    """Candidate grasp frames. `extents` are the object's sizes along its principal axes; `rng`
    (numpy Generator, or None for the bare grid) perturbs them (perturbed: spins a quarter of
    their spacing, tilts half a tilt step, positions half a displacement step)."""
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
    step = inertia.axes * extents / (4 * (displacements + 1))
    return perturbed(frames, rng, step, np.pi / (2 * spins), tilt / 2)


def vertical_axes(inertia: Inertia, down, equal: float = 0.05) -> np.ndarray:
    """The principal axes, with any two of (nearly) equal moments -- a body of revolution, whose
    principal axes in that plane are any orthogonal pair -- turned in their plane so that one
    is as close to `down` as the plane allows (a cylinder lying on a table: vertical, not at an
    arbitrary slant)."""
    axes = inertia.axes.copy()
    m = np.abs(inertia.moments)
    for i, j in ((0, 1), (1, 2), (0, 2)):
        if abs(m[i] - m[j]) <= equal * max(m[i], m[j]):
            k = 3 - i - j
            along = down - (down @ axes[:, k]) * axes[:, k]
            if np.linalg.norm(along) < 1e-9:
                break
            axes[:, i] = along / np.linalg.norm(along)
            axes[:, j] = np.cross(axes[:, k], axes[:, i]) * np.sign(np.linalg.det(inertia.axes))
            if np.linalg.det(axes) < 0:
                axes[:, j] *= -1
            break
    return axes


def support_frame_batches(inertia: Inertia, extents, vertices, down, *, tip_clearance: float,
                          tilt: float = np.radians(10), tilts: int = 2, spins: int = 12,
                          displacements: int = 3, cone: float = np.radians(60), rng=None):
    """Later grasp frames (Alg. 8 with more orientations and positions), for an object whose first
    frames gave force-closure grasps that all collided: the approach directions among the six
    inertial axis directions that point downward (within `cone` of `down`, the world's vertical
    in the object frame; at least the most downward one), most downward first, so that an object
    on a support is approached from above; on each, more tilts about X and Y (`tilts` steps of
    `tilt`), more spins about the axis, and displacements combined along the two other axes
    (`displacements` steps each way, 1/(2 (displacements + 1)) of the extent apart), nearest
    the mass centre first. Along the approach axis the frame is displaced back, if needed, so that
    the fingertip plane stays `tip_clearance` inside the object's far end (the side it stands on
    when approached from above): the fingertips then clear what it stands on.

    `rng`: perturbations as grasp_frames'. Yields (M, 4, 4) frame arrays, one per position."""
    extents = np.asarray(extents, dtype=float)
    down = np.asarray(down, float) / np.linalg.norm(down)
    axes = vertical_axes(inertia, down)
    base = six_axes(axes)
    cosines = base[:, :, 2] @ down
    order = [a for a in np.argsort(-cosines, kind="stable") if cosines[a] >= np.cos(cone)]
    order = order or [int(np.argmax(cosines))]
    angles = [0.0] + [s * k * tilt for k in range(1, tilts + 1) for s in (1, -1)]
    tilt_rots = [_rot(0, ax) @ _rot(1, ay) for ax, ay in itertools.product(angles, angles)]
    tilt_rots.sort(key=lambda r: np.arccos(np.clip(r[2, 2], -1, 1)))  # least tilted first
    spin_rots = np.array([_rot(2, 2 * np.pi * k / spins) for k in range(spins)])
    grid = np.array([(i, j) for i in range(-displacements, displacements + 1)
                     for j in range(-displacements, displacements + 1)], float)
    for a in order:
        rot0 = base[a]
        rots = np.einsum("ij,sjk,tkl->stil", rot0, spin_rots, np.array(tilt_rots)).reshape(-1, 3, 3)
        approach = rot0[:, 2]
        k = int(np.argmax(np.abs(axes.T @ approach)))
        u, v = [axes[:, j] * extents[j] / (2 * (displacements + 1)) for j in range(3) if j != k]
        offsets = grid[:, :1] * u + grid[:, 1:] * v
        offsets = offsets[np.argsort(np.linalg.norm(offsets, axis=1), kind="stable")]
        far = float(((vertices - inertia.center) @ approach).max())
        back = max(0.0, tip_clearance - far)
        for off in offsets:
            frames = np.repeat(np.eye(4)[None], len(rots), 0)
            frames[:, :3, :3] = rots
            frames[:, :3, 3] = inertia.center + off - back * approach
            step = np.stack([u, v, np.zeros(3)], 1) / 2
            yield perturbed(frames, rng, step, np.pi / (2 * spins), tilt / 2)
