"""One object model of the world: its checked mesh, pose and mass properties (thesis 2.1.1:
"the object model and location are the input for gP"; 3.2.2: mass centre, inertia, axes).

The mesh checks and volume integrals are imap_core's (`mesh_check`, `inertia`), the same gP
would make: ObjMod refuses what gP could not use, with ObjMod's names for it.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np

from imap_core.inertia import inertia
from imap_core.mesh_check import MeshError, checked_mesh

from .errors import ObjmodError

DEFAULT_DENSITY = 500.0  # kg/m^3 (wood, plastic): the thesis gives no object masses
REVISIONS = itertools.count(1)   # every model built is a new mesh: its revision (a moved model keeps it)
RENAMED = {"gp::degenerate_mesh": "objmod::no_volume", "gp::not_watertight": "objmod::not_watertight"}


@dataclass(frozen=True)
class Model:
    id: str
    source: str
    vertices: np.ndarray     # object frame, metres (as checked/repaired)
    faces: np.ndarray
    pose: np.ndarray         # 4x4, object frame in the world
    mass: float
    center: np.ndarray       # mass centre, object frame
    inertia: np.ndarray      # 3x3 about the mass centre, object frame, kg m^2
    axes: np.ndarray         # 3x3, columns: principal axes by increasing moment
    moments: np.ndarray
    fixed: bool = False      # furniture: never grasped nor attached
    support: bool = False    # fixed, and its top is a support surface
    note: str = ""           # repairs made to the mesh
    revision: int = 0        # this mesh's number in ObjMod (poster readers rebuild on a new one)

    def moved(self, pose) -> "Model":
        return replace(self, pose=np.array(pose, dtype=float))


def build(id: str, source: str, vertices, faces, pose=None, density: float = 0.0,
          fixed: bool = False, support: bool = False) -> Model:
    """A model with its mass properties; ObjmodError if the mesh cannot be one (nothing kept)."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if len(v) == 0 or len(f) == 0:
        raise ObjmodError("objmod::empty_mesh", f"{id}: {len(v)} vertices, {len(f)} triangles")
    density = density or DEFAULT_DENSITY
    if density < 0:
        raise ObjmodError("genom::bad_input", f"{id}: density {density} < 0")
    try:
        mesh, note = checked_mesh(v, f)
    except MeshError as e:
        raise ObjmodError(RENAMED.get(e.name, e.name), f"{id}: {e.detail}") from None
    props = inertia(mesh)
    return Model(id=id, source=source, vertices=np.asarray(mesh.vertices, float),
                 faces=np.asarray(mesh.faces, np.int64),
                 pose=np.eye(4) if pose is None else np.array(pose, dtype=float),
                 mass=density * props.volume, center=props.center, inertia=density * props.tensor,
                 axes=props.axes, moments=density * props.moments, fixed=fixed,
                 support=support and fixed, note=note, revision=next(REVISIONS))
