"""Mass centre, inertia tensor and principal axes of a closed mesh (thesis 3.2.2, eq. 3.1-3.5).

trimesh computes the volume integrals exactly (Mirtich's algorithm reduced to surface integrals by
the divergence theorem). The six inertial axis directions are the three principal axes in both
senses; they give the grasp frames' approach directions (thesis Alg. 8).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh


@dataclass(frozen=True)
class Inertia:
    center: np.ndarray       # mass centre (object frame)
    tensor: np.ndarray       # 3x3 about the mass centre, unit density
    axes: np.ndarray         # 3x3, columns: principal axes by increasing moment, right-handed
    moments: np.ndarray      # principal moments
    radius: float            # r: the largest distance from the mass centre to the surface
    volume: float


def inertia(mesh: trimesh.Trimesh) -> Inertia:
    center = np.asarray(mesh.center_mass, dtype=float)
    tensor = np.asarray(mesh.moment_inertia, dtype=float)  # about the mass centre, density 1
    moments, axes = np.linalg.eigh(tensor)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    radius = float(np.linalg.norm(mesh.vertices - center, axis=1).max())
    return Inertia(center, tensor, axes, moments, radius, float(mesh.volume))


def six_axes(axes: np.ndarray) -> np.ndarray:
    """(6, 3, 3) rotations whose Z column is each principal axis in both senses (X, Y the others)."""
    out = []
    for k in range(3):
        z = axes[:, k]
        x = axes[:, (k + 1) % 3]
        for sign in (1.0, -1.0):
            zz, xx = sign * z, x
            out.append(np.column_stack([xx, np.cross(zz, xx), zz]))
    return np.array(out)


def given(vertices, volume: float, mass: float, center, tensor, axes, moments) -> Inertia:
    """The mass properties published with a mesh (a mass, its tensor and moments at its density)
    at unit density, as `inertia` gives them: not integrated again."""
    density = mass / volume
    center = np.asarray(center, dtype=float)
    radius = float(np.linalg.norm(np.asarray(vertices, float) - center, axis=1).max())
    return Inertia(center, np.asarray(tensor, float).reshape(3, 3) / density, np.asarray(axes, float),
                   np.asarray(moments, float) / density, radius, float(volume))
