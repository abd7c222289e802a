"""The L-infinity quality (Ferrari-Canny Q_inf, thesis 1.9) of many three-contact grasps, exact, no qhull.

The wrench set is the Minkowski sum of the contacts' sets conv({0} U W_i), W_i the m primitive
wrenches w = (f, c_i x f) of contact i's cone edges f (c_i over r, as quality.linf_quality).
Its support function in a direction a = (v, omega) is h(a) = sum_i max(0, max_f g_i . f), with
g_i = v + omega x c_i the velocity of the rigid motion a at contact i, and the quality, the
distance from the origin to the boundary, is the least h(a) / |a|. Every direction gives an
upper bound, and the least is reached at a facet's normal, so h is evaluated at every candidate
facet normal and the least value taken: no supporting test is needed.

A facet of the sum is a sum of faces of the three pyramids P_i = conv(0, f_i1..f_im) whose
directions span 5 dimensions, and one can always pick faces whose constraints on a are
independent (5 in all): the whole pyramid (g_i = 0: 3), a 2-face (the base, g_i || n_i, or a side
triangle 0 f_l f_l+1, g_i || f_l x f_l+1: 2), an edge (a base edge, g_i . (f_l+1 - f_l) = 0, or a
side edge, g_i . f_l = 0: 1), a vertex (0). So the candidates are:
  - two 2-faces and an edge (3 (m + 1)^2 2m): g_i = alpha p_i, g_j = beta p_j, rigid iff
    (g_i - g_j) . (c_i - c_j) = 0, then one rotation gamma about the line c_i c_j is left, fixed
    by the edge's constraint at c_k;
  - a whole pyramid and two edges (3 (2m)^2): a rotation about c_i, omega normal to d_j x t_j and
    d_k x t_k (d = c - c_i);
  - two whole pyramids: the rotation about the line c_i c_j (a whole pyramid and a 2-face reduce to
    it unless the 2-face's normal is across that line).
Both senses of each direction are evaluated. The tests check it against qhull (quality.linf_quality).
"""
from __future__ import annotations

import numpy as np

from imap_core.vector import cross, dot

from .force_closure import cone_edges

CHUNK = 64      # grasps per vectorised pass
I, J, K = [0, 1, 2], [1, 2, 0], [2, 0, 1]   # the three roles' contacts, in the three cyclic orders


def linf_qualities(points, normals, center, radius, mu: float, m: int = 4, limits=None, hold: bool = False):
    """(N,) L-infinity quality of each grasp (contacts (N, 3, 3), inward unit normals), torques
    over r: the value of quality.linf_quality(force_closure.primitive_wrenches(...)) per grasp.

    `limits` (N, 3) or (3,): each contact's normal force bound (default 1: the wrench sets are
    conv({0} U limit_i W_i); a face's directions do not change with its scale, so the candidate
    normals are the same). `hold`: also (N,) the L-infinity hold quality, the set cut by the pure
    forces at the mass centre (zero torque): the largest force there, in every direction, that the
    contacts resist within their bounds (each candidate a = (v, omega) bounds the cut at h(a) / |v|);
    with bounds in newtons it is in newtons, to compare with the weight and the carry's inertia."""
    points = np.asarray(points, float).reshape(-1, 3, 3)
    normals = np.asarray(normals, float).reshape(-1, 3, 3)
    radius = np.broadcast_to(np.asarray(radius, float), (len(points),))
    limits = np.broadcast_to(np.ones(3) if limits is None else np.asarray(limits, float), (len(points), 3))
    c = (points - center) / radius[:, None, None]
    f = cone_edges(normals, mu, m, points)                       # (N, 3, m, 3)
    out = np.zeros((2, len(points)))
    for i in range(0, len(points), CHUNK):
        out[:, i:i + CHUNK] = _chunk(f[i:i + CHUNK], c[i:i + CHUNK], normals[i:i + CHUNK], limits[i:i + CHUNK])
    return (out[0], out[1]) if hold else out[0]


def _chunk(f, c, n, limits):
    k, m = len(f), f.shape[2]
    nxt = np.roll(f, -1, 2)
    faces2 = np.concatenate([n[:, :, None], cross(f, nxt)], 2)  # (k, 3, m + 1, 3): base, side triangles
    edges = np.concatenate([nxt - f, f], 2)                     # (k, 3, 2m, 3): base edges, side edges
    ci, cj, ck = c[:, I], c[:, J], c[:, K]                      # (k, 3 orders, 3)
    dj, dk, cij = cj - ci, ck - ci, ci - cj

    # two whole pyramids: the rotation about the line c_i c_j
    omegas = [dj]
    # a whole pyramid at i, edges t_j, t_k: omega normal to d_j x t_j and d_k x t_k
    aj = cross(dj[:, :, None], edges[:, J])                     # (k, 3, 2m, 3)
    ak = cross(dk[:, :, None], edges[:, K])
    omegas.append(cross(aj[:, :, :, None], ak[:, :, None]).reshape(k, -1, 3))
    centres = [ci, np.repeat(ci, (2 * m) ** 2, 1)]              # the rotations' centres c_i
    omega_r = np.concatenate(omegas, 1)
    v_r = -cross(omega_r, np.concatenate(centres, 1))

    # 2-faces p_i, p_j at i and j (g_i = alpha p_i, g_j = beta p_j), an edge t at k
    pi, pj = faces2[:, I][:, :, :, None], faces2[:, J][:, :, None]          # (k, 3, F, 1, 3), (k, 3, 1, F, 3)
    e = cij[:, :, None, None]
    alpha, beta = dot(pj, e), dot(pi, e)                                  # rigid: alpha p_i.cij = beta p_j.cij
    omega0 = cross(e, alpha[..., None] * pi - beta[..., None] * pj) / dot(cij, cij)[:, :, None, None, None]
    v0 = alpha[..., None] * pi - cross(omega0, ci[:, :, None, None])
    gk0 = v0 + cross(omega0, ck[:, :, None, None])                          # (k, 3, F, F, 3)
    t = edges[:, K]                                                         # (k, 3, 2m, 3)
    den = dot(cross(cij, dk)[:, :, None], t)[:, :, None, None]             # (k, 3, 1, 1, 2m): d(g_k . t)/d gamma
    gam = -np.einsum("npabx,npex->npabe", gk0, t)                           # (k, 3, F, F, 2m)
    # (alpha, beta, omega0, v0) den + gamma (cij, -cij x c_i): the motion, scaled by den
    omega_f = omega0[..., None, :] * den[..., None] + gam[..., None] * e[..., None, :]
    v_f = v0[..., None, :] * den[..., None] - gam[..., None] * cross(cij, ci)[:, :, None, None, None]

    omega = np.concatenate([omega_r, omega_f.reshape(k, -1, 3)], 1)
    v = np.concatenate([v_r, v_f.reshape(k, -1, 3)], 1)
    g = v[:, :, None] + cross(omega[:, :, None], c[:, None])                # (k, K, 3, 3)
    s = np.einsum("nkia,nila->nkil", g, f)                                  # g_i . f_il  (k, K, 3, m)
    up = (np.maximum(s.max(-1), 0.0) * limits[:, None]).sum(-1)
    down = (np.maximum(-s.min(-1), 0.0) * limits[:, None]).sum(-1)
    force = np.sqrt(dot(v, v))
    norm = np.sqrt(force ** 2 + dot(omega, omega))
    ok = norm > 1e-12 * np.maximum(np.abs(g).max((-1, -2)), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.minimum(up, down)
        best = np.where(ok, h / norm, np.inf).min(1)
        cut = np.where(ok & (force > 1e-12 * norm), h / force, np.inf).min(1)
    inside = np.isfinite(best) & (best > 0)
    return np.where(inside, best, 0.0), np.where(inside & np.isfinite(cut), cut, 0.0)
