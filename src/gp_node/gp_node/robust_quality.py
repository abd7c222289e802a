"""Robust grasp quality: the expected L1 quality under perturbations (beyond the thesis: its
perspectives, 6.2, and Dex-Net's robust Ferrari-Canny, Mahler et al. 2016-2017).

Each contact of a grasp is moved on the surface (a Gaussian step of `position` m in its tangent
plane, then cast back onto the mesh along the inward normal: the perturbed point's own facet
gives its normal, so a contact near an edge or on a curved patch sees the surface it may slide
to), its normal is then turned by a Gaussian angle of `normal` rad, and the friction coefficient
is drawn around mu (`friction`, relative); the L1 quality (eq. 3.14-3.16, l1_batch) of every
sample is computed in one batch (m = EDGES cone edges: a few ms for 20 grasps) and averaged, a
contact that falls off the surface counting 0; the hold quality (l1_batch) of the same samples too:
its expectation is gP's ranking value (planner).
All grasps x samples at once; the draws come from the request's seeded generator.
"""
from __future__ import annotations

import numpy as np

from imap_core.vector import cross

from .l1_batch import l1_qualities

SAMPLES = 4
EDGES = 6                 # friction cone edges of the samples (a sample costs ~0.6 plain L1 at m = 8)
POSITION = 0.002          # m, standard deviation of a contact's slide on the surface
NORMAL = np.radians(3.0)  # rad, of a normal's error
FRICTION = 0.1            # relative, of the friction coefficient's
REACH = 0.005             # m: the perturbed point is cast from this far outside the surface


def _tangents(n):
    """Two unit vectors across each unit normal (..., 3)."""
    helper = np.where(np.abs(n[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    t1 = cross(n, helper)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    return t1, cross(n, t1)


def robust_l1(caster, points, normals, center, radius, mu: float, rng, m: int = EDGES,
              samples: int = SAMPLES, position: float = POSITION, normal: float = NORMAL,
              friction: float = FRICTION, hold: bool = False):
    """(N,) expected L1 quality of grasps (contacts (N, 3, 3), inward unit normals, object frame)
    over `samples` perturbations each; `hold`: and (N,) the expected hold quality (l1_batch: the
    force at the mass centre it resists in every direction), of the same samples."""
    points = np.asarray(points, float).reshape(-1, 3, 3)
    normals = np.asarray(normals, float).reshape(-1, 3, 3)
    n = len(points)
    if not n:
        return (np.zeros(0), np.zeros(0)) if hold else np.zeros(0)
    p = np.repeat(points[:, None], samples, 1)                          # (N, S, 3, 3)
    nin = np.repeat(normals[:, None], samples, 1)
    t1, t2 = _tangents(nin)
    step = rng.normal(0, position, (n, samples, 3, 2))
    moved = p + step[..., :1] * t1 + step[..., 1:] * t2
    hit, on, faces, _ = caster.first((moved - REACH * nin).reshape(-1, 3), nin.reshape(-1, 3))
    hit = hit.reshape(n, samples, 3)
    on = np.where(hit[..., None], on.reshape(n, samples, 3, 3), p)
    surf = np.where(hit[..., None], -caster.normals[np.maximum(faces, 0)].reshape(n, samples, 3, 3), nin)
    axis1, axis2 = _tangents(surf)
    tilt = rng.normal(0, normal, (n, samples, 3, 2))
    turned = surf + tilt[..., :1] * axis1 + tilt[..., 1:] * axis2
    turned /= np.linalg.norm(turned, axis=-1, keepdims=True)
    mus = np.maximum(mu * (1 + rng.normal(0, friction, n * samples)), 1e-3).reshape(-1, 1, 1, 1)
    radius = np.repeat(np.broadcast_to(np.asarray(radius, float), (n,)), samples)
    q, h = l1_qualities(on.reshape(-1, 3, 3), turned.reshape(-1, 3, 3), center, radius, mus, m, hold=True)
    kept = hit.all(-1).reshape(-1)
    q, h = (np.where(kept, x, 0.0).reshape(n, samples).mean(1) for x in (q, h))
    return (q, h) if hold else q
