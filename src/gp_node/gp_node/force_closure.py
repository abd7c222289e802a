"""Force closure of three hard-finger contacts with Coulomb friction (thesis 3.4.1, [Li 03]).

Li's reduction of the 3D problem to 2D: the grasp is force-closure iff (1) every friction cone
meets the contact plane S_p (through the three contacts) in a planar sector bounded by unit
vectors n_i1, n_i2 (equilibrium needs the contact forces in S_p: a force leaving the plane has a
moment about the line through the other two contacts), and (2) those sectors form a 2D
force-closure grasp in S_p. Condition (2) is decided here exactly and in closed form: the six
planar wrenches (n_ij, C_i x n_ij) positively span R^3, i.e. no plane through the origin leaves
them all on one side; such a plane, if one exists, can be turned until it contains two of them,
so the 15 normals w_a x w_b are the only candidates (Li's intersection points B_jk of boundary
lines, eq. 3.13, are the same test in point form). Vectorised over candidates: arrays (N, 3, 3)
of contact points and inward unit normals.
"""
from __future__ import annotations

import itertools

import numpy as np

from imap_core.friction import cone_edges  # noqa: F401  (used here and by l1_batch)
from imap_core.vector import cross

EPS = 1e-9
PAIRS = np.array(list(itertools.combinations(range(6), 2)))


CHUNK = 32768  # candidates per vectorised pass (keeps the temporaries in cache)


def li_force_closure(points: np.ndarray, normals: np.ndarray, mu: float) -> np.ndarray:
    """(N,) bool: force closure of each contact triple (points, inward unit normals)."""
    points = np.asarray(points, float).reshape(-1, 3, 3)
    normals = np.asarray(normals, float).reshape(-1, 3, 3)
    out = np.zeros(len(points), dtype=bool)
    for i in range(0, len(points), CHUNK):
        out[i:i + CHUNK] = _li_chunk(points[i:i + CHUNK], normals[i:i + CHUNK], mu)
    return out


def _li_chunk(points, normals, mu):
    e1, e2 = points[:, 1] - points[:, 0], points[:, 2] - points[:, 0]
    plane = cross(e1, e2)
    size2 = np.einsum("ni,ni->n", plane, plane)
    ok = size2 > EPS**2 * np.einsum("ni,ni->n", e1, e1) * np.einsum("ni,ni->n", e2, e2)  # not collinear
    # (1) each cone meets S_p in a sector: the normal's angle beta to the plane below atan(mu),
    # sin^2 beta < mu^2 / (1 + mu^2), with the plane's normal not yet unit
    n_p = np.einsum("nij,nj->ni", normals, plane)
    ok &= ((1.0 + mu * mu) * (n_p * n_p) < (mu * mu) * size2[:, None]).all(1)
    idx = np.flatnonzero(ok)
    if not len(idx):
        return ok
    points, normals = points[idx], normals[idx]
    plane = plane[idx] / np.sqrt(size2[idx])[:, None]
    rel = points - points.mean(1, keepdims=True)
    rel /= np.sqrt(np.einsum("nij,nij->ni", rel, rel).max(1))[:, None, None]   # scale-free
    cos_alpha = 1.0 / np.sqrt(1.0 + mu * mu)
    sin_beta = np.einsum("nij,nj->ni", normals, plane)
    cos_half = cos_alpha / np.sqrt(1.0 - sin_beta**2)          # sector half-angle (cos, sin)
    sin_half = np.sqrt(np.maximum(1.0 - cos_half**2, 0.0))
    # 2D frame of S_p: contact coordinates and the in-plane directions of the normals
    e1 = e1[idx] / np.sqrt(np.einsum("ni,ni->n", e1[idx], e1[idx]))[:, None]
    e2 = cross(plane, e1)
    cx, cy = np.einsum("nij,nj->ni", rel, e1), np.einsum("nij,nj->ni", rel, e2)
    tx, ty = np.einsum("nij,nj->ni", normals, e1), np.einsum("nij,nj->ni", normals, e2)
    tn = np.sqrt(tx * tx + ty * ty)
    tx, ty = tx / tn, ty / tn
    # sector boundaries n_i1, n_i2 (rotations of t by +-half) and their planar wrenches
    fx = np.concatenate([cos_half * tx - sin_half * ty, cos_half * tx + sin_half * ty], 1)
    fy = np.concatenate([sin_half * tx + cos_half * ty, -sin_half * tx + cos_half * ty], 1)
    cx, cy = np.concatenate([cx, cx], 1), np.concatenate([cy, cy], 1)
    wz = cx * fy - cy * fx                                      # (n, 6) moments
    a, b = PAIRS[:, 0], PAIRS[:, 1]
    # (2) positive span of R^3: no u = w_a x w_b with every w on one side of its plane
    ux = fy[:, a] * wz[:, b] - wz[:, a] * fy[:, b]
    uy = wz[:, a] * fx[:, b] - fx[:, a] * wz[:, b]
    uz = fx[:, a] * fy[:, b] - fy[:, a] * fx[:, b]
    norm_u = np.sqrt(ux * ux + uy * uy + uz * uz)               # (n, 15)
    hi = lo = None
    for c in range(6):                                          # u . w_c, extremes over c
        d = ux * fx[:, c, None] + uy * fy[:, c, None] + uz * wz[:, c, None]
        hi, lo = (d, d) if hi is None else (np.maximum(hi, d), np.minimum(lo, d))
    tol = EPS * norm_u
    separated = (((hi <= tol) | (lo >= -tol)) & (norm_u > EPS)).any(1)
    ok[idx] = ~separated
    return ok


def primitive_wrenches(points, normals, center, radius, mu: float, m: int = 8) -> np.ndarray:
    """(N, 3m, 6) wrenches [f, (c - centre) x f / r] of the cone edges (torques scaled by 1/r)."""
    f = cone_edges(normals, mu, m, points)                             # (N, 3, m, 3)
    radius = np.asarray(radius, float)
    radius = radius.reshape(-1, 1, 1, 1) if radius.ndim else radius
    arm = (np.asarray(points, float) - center)[..., None, :] / radius   # (N, 3, 1, 3)
    tau = cross(np.broadcast_to(arm, f.shape), f)
    return np.concatenate([f, tau], -1).reshape(len(f), -1, 6)


def hull_force_closure(points, normals, mu: float, m: int = 8, center=None, radius=None) -> np.ndarray:
    """The general test: the origin strictly inside the convex hull of the primitive wrenches."""
    from .quality import l1_quality

    points = np.asarray(points, float).reshape(-1, 3, 3)
    center = points.mean(1, keepdims=True) if center is None else center
    if radius is None:
        radius = np.maximum(np.linalg.norm(points - center, axis=2).max(1), 1e-12)
    w = primitive_wrenches(points, normals, center, radius, mu, m)
    return np.array([l1_quality(x) > 1e-9 for x in w])
