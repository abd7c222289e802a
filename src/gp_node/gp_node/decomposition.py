"""OD_op: object decomposition (thesis 2.1.9, chapter 4), on closed triangle meshes.

- Inertial-axes decomposition (IAD, section 4.3, Alg. 12): the plane through the mass centre
  normal to an inertial axis cuts the object into two closed parts, the cross section triangulated
  into both (manifold3d's exact plane split). One pair per axis; applied again to a part, it
  decomposes recursively. The parts are not convex in general.
- Approximate convex decomposition (section 4.4): lambda-approximate convex components, by the
  thesis' own cut at the deepest notch [Lien 05] (lien_amato.py: method approximate_convex), or
  by CoACD (Wei et al. 2022, cutting planes chosen by tree search: method coacd), bounded (a
  coarse preprocess, a short tree search, few hulls, the input decimated) and cached per mesh;
  its components are the convex hulls of the parts.
- Concavity (section 4.4.1): how far the deepest notch lies below the convex hull's bridges
  (lien_amato.concavity; 0 for a convex object).
"""
from __future__ import annotations

import hashlib
import multiprocessing

import coacd
import fast_simplification
import manifold3d
import numpy as np
import trimesh

from imap_core.errors import NamedError
from imap_core.inertia import inertia

from . import lien_amato

coacd.set_log_level("error")


class DecompositionError(NamedError):
    pass


def _manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    solid = manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32),
                                                tri_verts=np.asarray(mesh.faces, np.uint32)))
    if solid.status() != manifold3d.Error.NoError:
        raise DecompositionError("gp::not_watertight", f"the mesh is not a closed manifold ({solid.status()})")
    return solid


def _trimesh(solid: manifold3d.Manifold) -> trimesh.Trimesh:
    m = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(m.vert_properties[:, :3], float), np.asarray(m.tri_verts, np.int64))


def split(mesh: trimesh.Trimesh, normal, point) -> tuple[trimesh.Trimesh, trimesh.Trimesh]:
    """The parts of `mesh` on the positive and the negative side of the plane (normal, point),
    each closed by the cross section. Raises gp::no_partition when the plane misses the object."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    above, below = _manifold(mesh).split_by_plane(tuple(normal), float(normal @ np.asarray(point, float)))
    if above.is_empty() or below.is_empty():
        raise DecompositionError("gp::no_partition", "the cutting plane does not cross the object")
    return _trimesh(above), _trimesh(below)


def inertial_axes_pairs(mesh: trimesh.Trimesh) -> list[tuple[trimesh.Trimesh, trimesh.Trimesh]]:
    """Alg. 12: one pair of parts per inertial axis, cut through the mass centre normal to that
    axis; the axis of smallest moment (the object's length) first."""
    ia = inertia(mesh)
    return [split(mesh, ia.axes[:, k], ia.center) for k in range(3)]


def concavity(mesh: trimesh.Trimesh, samples: int = 20000, seed: int = 0) -> float:
    """Section 4.4.1: the length of the straight line from the deepest notch to the convex hull
    (m), from `samples` points on the hull (lien_amato.pocket_points)."""
    return lien_amato.concavity(mesh, samples, seed)


def approximate_convex(mesh: trimesh.Trimesh, threshold: float = 0.05) -> tuple[list[trimesh.Trimesh], float]:
    """Section 4.4, Alg. 13-14 (lien_amato.decompose): closed lambda-approximate convex parts,
    largest first, and the concavity left (m); lambda = threshold x the object's size."""
    return lien_amato.decompose(mesh, threshold)


COACD = dict(preprocess_resolution=30, resolution=500, mcts_nodes=8, mcts_iterations=20,
             mcts_max_depth=2)      # CoACD's defaults (50, 2000, 20, 150, 3) take minutes on 16k facets
COACD_FACETS = 1500                 # larger meshes are decimated first (quadric, fast_simplification)
COACD_SECONDS = 10.0                # its time budget: past it, the run is stopped (gp::timeout)
_coacd_cache: dict = {}


def _run_coacd(v, f, threshold, max_parts, seed, out):
    parts = coacd.run_coacd(coacd.Mesh(v, f), threshold=threshold, max_convex_hull=max_parts, seed=seed, **COACD)
    out.send([(np.asarray(pv), np.asarray(pf)) for pv, pf in parts])


def coacd_parts(mesh: trimesh.Trimesh, threshold: float = 0.05, max_parts: int = 12, seed: int = 0,
                budget: float = COACD_SECONDS) -> list[trimesh.Trimesh]:
    """Section 4.4 by CoACD: convex components (threshold: its concavity bound, relative to the
    object's size), largest first, at most `max_parts` (merged); cached per mesh and settings. It
    runs in a child process, stopped after `budget` seconds (DecompositionError gp::timeout)."""
    key = (hashlib.sha1(np.ascontiguousarray(mesh.vertices).tobytes() + np.ascontiguousarray(mesh.faces).tobytes()
                        ).hexdigest(), threshold, max_parts, seed)
    if key not in _coacd_cache:
        v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32)
        if len(f) > COACD_FACETS:
            v, f = fast_simplification.simplify(v.astype(np.float32), f, 1 - COACD_FACETS / len(f))
        ctx = multiprocessing.get_context("fork")
        recv, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_run_coacd, args=(np.asarray(v, float), np.asarray(f, np.int32), threshold,
                                                     max_parts, seed, send), daemon=True)
        child.start()
        ready = recv.poll(budget)
        parts = recv.recv() if ready else None
        child.terminate()
        child.join()
        if parts is None:
            raise DecompositionError("gp::timeout", f"CoACD did not finish within its {budget:.0f} s budget")
        if len(_coacd_cache) > 16:
            _coacd_cache.clear()
        _coacd_cache[key] = sorted((trimesh.Trimesh(pv, pf) for pv, pf in parts), key=lambda m: -m.volume)
    return list(_coacd_cache[key])


BACKENDS = {"inertial_axes": "inertial axes (Alg. 12)", "approximate_convex": "Lien-Amato ACD (Alg. 13-14)",
            "coacd": "CoACD"}


def od_parts(mesh: trimesh.Trimesh, method: str = "", axis: int = -1, threshold: float = 0.0):
    """OD_op's parts for a request: (parts, the backend that ran). inertial_axes (default): the
    pairs of every axis (axis -1) or one; approximate_convex: Lien-Amato; coacd: CoACD."""
    method = method or "inertial_axes"
    if method == "approximate_convex":
        parts = approximate_convex(mesh, threshold or 0.05)[0]
    elif method == "coacd":
        parts = coacd_parts(mesh, threshold or 0.05)
    else:
        pairs = inertial_axes_pairs(mesh)
        parts = [p for pair in (pairs if axis < 0 else [pairs[axis]]) for p in pair]
    return parts, BACKENDS[method]
