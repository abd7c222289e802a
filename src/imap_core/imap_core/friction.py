"""Coulomb friction cones discretised into m edges (thesis 3.4.2, eq. 3.14): the force closure and
quality tests of gP and the pictures of the viewer use the same cones."""
from __future__ import annotations

import numpy as np

DEFAULT_FRICTION = 0.5   # Coulomb coefficient when a request gives none

def cone_edges(normals: np.ndarray, mu: float, m: int = 8, points=None) -> np.ndarray:
    """(N, 3, m, 3): the m edges of each friction cone at unit normal height (thesis eq. 3.14).

    The edges start from the direction towards the next contact (projected on the tangent
    plane), so that the discretised cones turn with the object: the quality does not depend on
    how the object is placed."""
    normals = np.asarray(normals, float)
    if points is not None:
        ref = np.roll(np.asarray(points, float), -1, axis=-2) - points
    else:
        ref = np.zeros_like(normals)
    ref = ref - (ref * normals).sum(-1, keepdims=True) * normals
    fallback = np.where(np.abs(normals[..., :1]) < 0.9, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]))
    small = np.linalg.norm(ref, axis=-1, keepdims=True) < 1e-9
    t1 = np.where(small, np.cross(normals, fallback), ref)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(normals, t1)
    phi = 2 * np.pi * np.arange(m) / m
    return normals[..., None, :] + mu * (np.cos(phi)[:, None] * t1[..., None, :]
                                         + np.sin(phi)[:, None] * t2[..., None, :])
