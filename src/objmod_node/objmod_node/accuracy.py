"""How close a model built from views is to the true mesh (thesis 5.2.3; for the tests and the
benchmark of issue 18): the symmetric Hausdorff distance between the two surfaces and the relative
error of the enclosed volume."""
from __future__ import annotations

import numpy as np
import trimesh


def _mesh(m) -> trimesh.Trimesh:
    if isinstance(m, trimesh.Trimesh):
        return m
    v, f = m
    return trimesh.Trimesh(np.asarray(v, float).reshape(-1, 3), np.asarray(f, np.int64).reshape(-1, 3),
                           process=False)


def directed(a: trimesh.Trimesh, b: trimesh.Trimesh, samples: int, seed: int = 0) -> np.ndarray:
    """The distances (m) of `samples` points on a's surface (uniform by area) to b's surface (the
    nearest point of its triangles, trimesh.proximity)."""
    pts, _ = trimesh.sample.sample_surface(a, samples, seed=seed)
    _, dist, _ = trimesh.proximity.closest_point(b, pts)
    return np.asarray(dist, float)


def hausdorff(a_vertices, a_faces, b_vertices, b_faces, samples: int = 20000, seed: int = 0,
              both: bool = False):
    """The symmetric Hausdorff distance (m) between two surfaces: the largest distance of a point of
    either to the other surface, over `samples` surface points of each (against the other's
    triangles, not its samples). both: the two directed distances (a to b, b to a) instead."""
    a = _mesh((a_vertices, a_faces))
    b = _mesh((b_vertices, b_faces))
    ab = float(directed(a, b, samples, seed).max())
    ba = float(directed(b, a, samples, seed + 1).max())
    return (ab, ba) if both else max(ab, ba)


def volume(m) -> float:
    """The enclosed volume (m^3) of a mesh, a trimesh or (vertices, faces), duplicate vertices merged
    (the divergence theorem: a scanned mesh's few open seams change it little)."""
    mesh = _mesh(m).copy()
    mesh.merge_vertices()
    return abs(float(mesh.volume))


def volume_error(a, b) -> float:
    """The relative volume error of a against b: (V(a) - V(b)) / V(b), signed (a, b: a trimesh or a
    (vertices, faces) pair)."""
    vb = volume(b)
    if not vb > 0:
        raise ValueError("the reference mesh encloses no volume")
    return (volume(a) - vb) / vb
