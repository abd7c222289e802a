"""The L1 quality (thesis 3.5.1, eq. 3.14-3.16) of many three-contact grasps at once, exact, no qhull.

The primitive wrenches of contact i, w = (f, c_i x f) for the m cone edges f (c_i: the contact
relative to the mass centre, over r), are the vertices of a convex m-gon: the edges all satisfy
n_i . f = 1. A hyperplane a . w = b with a = (v, omega) takes at contact i the values g_i . f,
g_i = v + omega x c_i: the velocities of a rigid motion (g_i - g_j) . (c_i - c_j) = 0. A facet of
the hull of the three polygons is spanned by faces of them, and then by one of three patterns:
  - an edge of each polygon (m^3 candidates): g_i . f = b on the edge leaves g_i = b n_i + l_i e_i
    (e_i = d x p, d the edge, p a vertex); the three rigid constraints are a cyclic 3 x 4
    homogeneous system in (l_1, l_2, l_3, b), solved by its cofactors;
  - the whole of polygon i (g_i = b n_i), an edge of j and a vertex of k (6 m^2): three
    homogeneous equations in (omega, b), solved by triple products;
  - the whole of two polygons: a hyperplane through the origin, supporting iff the third cone lies
    on one side of the plane of the contacts (then the quality is 0).
A candidate is a supporting hyperplane iff each polygon lies on one side of its level b: the
polygons are convex, so this is checked at one point (the centre n_i of an edge's polygon, the two
neighbours of a vertex). The quality is the least b / |a| over the supporting candidates (extra
supporting non-facets only repeat an upper bound), 0 if the origin is not strictly inside. The
tests check it against qhull (quality.l1_quality) to 1e-9 on random grasps.
"""
from __future__ import annotations

import numpy as np

from imap_core.vector import cross, dot

from .force_closure import cone_edges

TOL = 1e-10     # relative tolerance of the one-side tests
CHUNK = 256     # grasps per vectorised pass (keeps the (n, m, m, m) arrays in cache)
E1, E2, E3 = (slice(None), slice(None), None, None), (slice(None), None, slice(None), None), \
    (slice(None), None, None, slice(None))   # an (n, m) array on the first, second, third axis of (n, m, m, m)
PERMUTATIONS = [(0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)]


def l1_qualities(points, normals, center, radius, mu: float, m: int = 8, hold: bool = False):
    """(N,) L1 quality of each grasp (contacts (N, 3, 3), inward unit normals), torques over r.

    Same value as quality.l1_quality(force_closure.primitive_wrenches(...)) for each grasp. `hold`:
    also (N,) the hold quality, the same hull cut by the pure forces at the mass centre (zero torque):
    the largest force there, in every direction, that a unit sum of contact forces resists (gravity
    and the accelerations of a carry act on the mass centre; thesis 3.2: the nearer the mass centre,
    the lower the forces that keep the object). A facet a . w <= b, a = (v, omega), bounds the cut at
    b / |v|; the least over the facets is its inradius, >= the L1 quality."""
    points = np.asarray(points, float).reshape(-1, 3, 3)
    normals = np.asarray(normals, float).reshape(-1, 3, 3)
    radius = np.broadcast_to(np.asarray(radius, float), (len(points),))
    c = (points - center) / radius[:, None, None]
    f = cone_edges(normals, mu, m, points)                       # (N, 3, m, 3)
    out = np.zeros((2, len(points)))
    for i in range(0, len(points), CHUNK):
        out[:, i:i + CHUNK] = _chunk(f[i:i + CHUNK], c[i:i + CHUNK], normals[i:i + CHUNK])
    return (out[0], out[1]) if hold else out[0]


def _twist(g, c):
    """(n, K, 6) motions (v, omega) whose velocities at the contacts c (n, 3, 3) are g (n, K, 3, 3)
    (rigid: only the parts that determine the motion are read)."""
    u, w = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]
    nn = cross(u, w)
    nu = cross(nn, u) / dot(u, u)[:, None]
    d2, d3 = g[:, :, 1] - g[:, :, 0], g[:, :, 2] - g[:, :, 0]   # omega x u, omega x w
    omega = (dot(d3, nn[:, None])[..., None] * u[:, None] - dot(d2, nn[:, None])[..., None] * w[:, None]
             + dot(d2, nu[:, None])[..., None] * nn[:, None]) / dot(nn, nn)[:, None, None]
    return np.concatenate([g[:, :, 0] - cross(omega, c[:, None, 0]), omega], -1)


def _least_offset(b, norm_a, sides, scale, norm_tol=None):
    """Least b / |a| over the candidates whose polygons all lie on one side (both senses); the
    one-side tests' tolerance scaled by `norm_tol` (default |a|)."""
    norm_tol = norm_a if norm_tol is None else norm_tol
    tol = TOL * norm_tol * scale.reshape((-1,) + (1,) * (b.ndim - 1))
    below = np.logical_and.reduce([s >= -tol for s in sides]) & (norm_tol > 0)
    above = np.logical_and.reduce([s <= tol for s in sides]) & (norm_tol > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.minimum(np.where(below, b / norm_a, np.inf), np.where(above, -b / norm_a, np.inf))
    return off.reshape(len(b), -1).min(1)


def _chunk(f, c, n):
    k, m = len(f), f.shape[2]
    scale = np.sqrt((f * f).sum(-1) + (cross(c[:, :, None], f) ** 2).sum(-1)).max((1, 2))  # max |w|
    u, w = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]
    plane = cross(u, w)
    collinear = dot(plane, plane) <= 1e-18 * dot(u, u) * dot(w, w)
    # two whole polygons: a cone on one side of the plane of the contacts
    side = np.einsum("nkmj,nj->nkm", f, plane)
    tol = TOL * np.sqrt(dot(plane, plane)) * np.sqrt((f * f).sum(-1)).max((1, 2))
    one_side = ((side >= -tol[:, None, None]).all(2) | (side <= tol[:, None, None]).all(2)).any(1)

    # an edge of each polygon: g_i = b n_i + l_i e_i, rigid constraints on (c_1 - c_2), (c_2 - c_3), (c_3 - c_1)
    d = np.roll(f, -1, 2) - f                                    # edges (n, 3, m, 3)
    e = cross(d, f)
    c12, c23, c31 = c[:, 0] - c[:, 1], c[:, 1] - c[:, 2], c[:, 2] - c[:, 0]
    A, F = dot(e[:, 0], c12[:, None])[E1], dot(e[:, 0], c31[:, None])[E1]
    B, C = dot(e[:, 1], c12[:, None])[E2], dot(e[:, 1], c23[:, None])[E2]
    D, E = dot(e[:, 2], c23[:, None])[E3], dot(e[:, 2], c31[:, None])[E3]
    u1, u2, u3 = (dot(n[:, i] - n[:, j], cij)[:, None, None, None]
                  for i, j, cij in ((0, 1, c12), (1, 2, c23), (2, 0, c31)))
    b = A * C * E - B * D * F                     # the system [[A, -B, 0, u1], [0, C, -D, u2], [-F, 0, E, u3]]
    l1 = -(C * E * u1 + B * E * u2 + B * D * u3)
    l2 = -(D * F * u1 + A * E * u2 + A * D * u3)
    l3 = -(C * F * u1 + B * F * u2 + A * C * u3)
    # |a|^2 for a = b a0 + sum l_i L_i (a0, L_i: the motions of g = n and of g_i = e_i), by their Gram matrix
    g = np.zeros((k, 3, m, 3, 3))
    for i in range(3):
        g[:, i, :, i] = e[:, i]
    basis = np.concatenate([_twist(n[:, None], c), _twist(g.reshape(k, 3 * m, 3, 3), c)], 1)
    diag = np.arange(m)

    def norm(gram):
        g0, gl = gram[:, 0, 1:].reshape(k, 3, m), gram[:, 1:, 1:].reshape(k, 3, m, 3, m)
        return np.sqrt(np.maximum(
            b * (b * gram[:, 0, 0, None, None, None] + 2 * (l1 * g0[:, 0][E1] + l2 * g0[:, 1][E2] + l3 * g0[:, 2][E3]))
            + l1 * (l1 * gl[:, 0, diag, 0, diag][E1] + 2 * l2 * gl[:, 0, :, 1, :, None] + 2 * l3 * gl[:, 0, :, 2, None, :])
            + l2 * (l2 * gl[:, 1, diag, 1, diag][E2] + 2 * l3 * gl[:, 1, None, :, 2, :])
            + l3 * l3 * gl[:, 2, diag, 2, diag][E3], 0.0))
    gram_v = np.einsum("nik,njk->nij", basis[..., :3], basis[..., :3])        # the force part (hold)
    norm_v = norm(gram_v)
    norm_a = norm(gram_v + np.einsum("nik,njk->nij", basis[..., 3:], basis[..., 3:]))
    kappa = dot(e, n[:, :, None])                  # b - g_i . n_i = -l_i kappa_i at the polygon's centre
    sides = [-l1 * kappa[:, 0][E1], -l2 * kappa[:, 1][E2], -l3 * kappa[:, 2][E3]]
    best = _least_offset(b, norm_a, sides, scale)
    hold = _least_offset(b, norm_v, sides, scale, norm_a)

    # polygon i whole (g_i = b n_i, v = b n_i - omega x c_i), an edge of j, a vertex of k
    for i, j, kk in PERMUTATIONS:
        dj, dk = c[:, j] - c[:, i], c[:, kk] - c[:, i]
        r1, r2 = cross(dj[:, None], d[:, j]), cross(dj[:, None], f[:, j])   # rows of the edge
        s1, s2 = dot(d[:, j], n[:, i, None]), dot(f[:, j], n[:, i, None]) - 1
        r3, s3 = cross(dk[:, None], f[:, kk]), dot(f[:, kk], n[:, i, None]) - 1  # row of the vertex
        r12 = cross(r1, r2)
        bb = np.einsum("nej,nvj->nev", r12, r3)                                   # (n, edge, vertex)
        omega = -(cross((s1[..., None] * r2 - s2[..., None] * r1)[:, :, None], r3[:, None])
                  + s3[:, None, :, None] * r12[:, :, None])
        v = bb[..., None] * n[:, i, None, None] - cross(omega, c[:, i, None, None])
        vv = dot(v, v)
        norm_v, norm = np.sqrt(vv), np.sqrt(vv + dot(omega, omega))
        sides = [bb * (1 - dot(n[:, i], n[:, j])[:, None, None]) - dot(omega, cross(dj, n[:, j])[:, None, None])]
        for nb in (np.roll(f[:, kk], 1, 1), np.roll(f[:, kk], -1, 1)):           # the vertex's neighbours
            sides.append(bb * (1 - dot(nb, n[:, i, None])[:, None]) - dot(omega, cross(dk[:, None], nb)[:, None]))
        best = np.minimum(best, _least_offset(bb, norm, sides, scale))
        hold = np.minimum(hold, _least_offset(bb, norm_v, sides, scale, norm))
    q, h = np.maximum(best, 0.0), np.maximum(hold, 0.0)
    zero = collinear | one_side | ~np.isfinite(q) | (q <= 0)
    q[zero], h[zero | ~np.isfinite(h)] = 0.0, 0.0
    return q, h
