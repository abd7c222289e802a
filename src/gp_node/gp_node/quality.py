"""Grasp quality (thesis 3.5): the wrench-space measures and the facet-border penalty.

- L1 (Ferrari-Canny, eq. 3.14-3.16): the distance from the origin to the nearest facet of the
  convex hull of the primitive wrenches (m-edge friction cones of unit height, torques scaled by
  1/r, r the largest distance from the mass centre: scale invariant). 0 if not force-closure.
- L-infinity: the same distance for the Minkowski sum of the contacts' wrench sets (with 0).
- Facet penalty (3.5.2): the inscribed circle of a contact's facet (centre I, radius R_c = area /
  semi-perimeter, eq. 3.17) and the circle of radius R_c/2 split the facet in three regions;
  contacts outside the inner circle (near the borders) are penalised.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

PENALTY = (1.0, 0.5, 0.2)   # quality factor of a contact in region 1 (centre), 2, 3 (border)


def _hull(wrenches: np.ndarray) -> ConvexHull | None:
    """conv(wrenches) (K, 6), or None if the wrenches do not span the 6D wrench space. Q0 (no
    pre-merging) is 3x faster here and gives the same distances (checked to 1e-14 on force-closure
    wrench sets); the default options are the fallback."""
    for options in ("Q0", None):
        try:
            return ConvexHull(wrenches, qhull_options=options)
        except (QhullError, ValueError):
            pass
    return None


def l1_quality(wrenches: np.ndarray) -> float:
    """Distance from the origin to the boundary of conv(wrenches) (K, 6); 0 if not inside."""
    hull = _hull(wrenches)
    if hull is None:
        return 0.0
    offsets = -hull.equations[:, -1]   # facet normals are unit: n.x + b <= 0 inside
    return float(max(offsets.min(), 0.0))


def hold_quality(wrenches: np.ndarray) -> float:
    """The hull conv(wrenches) (K, 6) cut by the pure forces (zero torque): the distance from the
    origin to the cut's boundary (l1_batch's `hold`, by qhull); 0 if the origin is not inside."""
    hull = _hull(wrenches)
    if hull is None:
        return 0.0
    offsets, forces = -hull.equations[:, -1], np.linalg.norm(hull.equations[:, :3], axis=1)
    if offsets.min() <= 0:
        return 0.0
    with np.errstate(divide="ignore"):
        return float((offsets / forces).min())


def linf_quality(wrenches: np.ndarray, contacts: int = 3) -> float:
    """L-infinity measure (each normal force at most 1): the hull of the Minkowski sum of the
    contacts' wrench sets conv({0} U W_i): sums of one primitive wrench, or none, per contact."""
    per = np.asarray(wrenches).reshape(contacts, -1, 6)
    per = np.concatenate([np.zeros((contacts, 1, 6)), per], 1)
    sums = per[0]
    for w in per[1:]:
        sums = (sums[:, None, :] + w[None, :, :]).reshape(-1, 6)
    return l1_quality(sums)


def facet_penalty(mesh, points: np.ndarray, faces: np.ndarray, min_radius: float = 0.0) -> np.ndarray:
    """(N,) product over contacts of the region factor; facets whose inscribed circle is smaller
    than `min_radius` (the fingertip covers several of them) are not penalised."""
    points = np.asarray(points, float).reshape(-1, 3)
    f = np.asarray(faces).reshape(-1)
    tri = mesh.vertices[mesh.faces[f]]                       # (K, 3, 3) corners A, B, C
    a = np.linalg.norm(tri[:, 1] - tri[:, 2], axis=1)        # side opposite A
    b = np.linalg.norm(tri[:, 2] - tri[:, 0], axis=1)
    c = np.linalg.norm(tri[:, 0] - tri[:, 1], axis=1)
    s = (a + b + c) / 2
    area = np.sqrt(np.maximum(s * (s - a) * (s - b) * (s - c), 0.0))   # Heron
    rc = area / np.maximum(s, 1e-300)                                   # eq. 3.17
    incentre = (a[:, None] * tri[:, 0] + b[:, None] * tri[:, 1] + c[:, None] * tri[:, 2]) \
        / np.maximum(2 * s, 1e-300)[:, None]
    d = np.linalg.norm(points - incentre, axis=1)
    factor = np.where(d <= rc / 2, PENALTY[0], np.where(d <= rc, PENALTY[1], PENALTY[2]))
    factor = np.where(rc > min_radius, factor, 1.0)
    n_contacts = np.asarray(faces).shape[-1] if np.asarray(faces).ndim > 1 else 1
    return factor.reshape(-1, n_contacts).prod(1)
