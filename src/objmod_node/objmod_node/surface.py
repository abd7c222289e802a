"""The object's closed surface from the fused views (thesis 5.2.3: ObjMod's model of an object built
from the camera's views, a closed mesh as every model must be for its mass properties, 3.2.2).

Marching cubes (Lorensen and Cline 1987, Lewiner et al.'s topologically consistent variant, as
scikit-image implements it) of the volume's signed distance field (tsdf.Volume.field), where a
voxel never seen but seen behind a surface counts as inside (the unseen side of the object is
closed, as the thesis' model closes the hidden faces) and the padded border and everything at or
below the floor as outside; only the connected parts holding seen surface are kept (not table
remnants, noise specks, nor unseen corners of the region), their voids filled; then decimated
(quadric edge collapse, fast_simplification) to at most `max_faces`, still closed and manifold (the
check every model passes, imap_core.mesh_check, finds nothing to repair).
"""
from __future__ import annotations

import fast_simplification
import numpy as np
import trimesh
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from skimage.measure import marching_cubes

from .errors import ObjmodError
from .tsdf import Volume

MAX_FACES = 20_000
MIN_FRACTION = 0.05      # a part with less seen surface than this fraction of the largest one's is noise
MIN_VOXELS = 8           # ... or with fewer seen surface voxels than this
REPAIRS = 5              # times the field is smoothed where the decimation opens the surface


class NothingSeen(ValueError):
    """No object surface was seen in the region (the caller's objmod::no_object_seen)."""


def closed_surface(volume: Volume, max_faces: int = MAX_FACES, min_fraction: float = MIN_FRACTION,
                   min_voxels: int = MIN_VOXELS, repairs: int = REPAIRS,
                   close_holes: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (N, 3) world frame, faces (M, 3)) of the closed, manifold surface of the seen object(s),
    at most `max_faces` triangles. NothingSeen if the views saw no surface above the floor;
    ObjmodError objmod::not_watertight if it cannot be made closed within `repairs`.

    close_holes: the inside's pinholes (the noise's, through thin walls: each a tunnel) are closed
    first (a morphological closing by a cube of 3 voxels, adding only). Where the decimation would
    still open the surface (it pinches the tiny tunnels left), the field is smoothed around those
    spots (a Gaussian of a voxel, over 3, 5, 7... voxels about them) and the surface made again, up
    to `repairs` times, the last one from voxels twice as big (a big voxel inside where any of its
    eight is: thin walls kept, thicker)."""
    if max_faces < 4:
        raise ValueError(f"max_faces {max_faces} < 4: no closed surface has fewer")
    _, occupied, _ = volume.states()
    if not occupied.any():
        raise NothingSeen(f"no surface seen above the floor in the region ({volume.views} views, "
                          f"{volume.shape[0]}x{volume.shape[1]}x{volume.shape[2]} voxels of {volume.voxel * 1e3:g} mm)")
    field = volume.field()
    inside = field < 0
    labels, n = ndimage.label(inside, structure=np.ones((3, 3, 3), bool))
    seen = np.bincount(labels[occupied], minlength=n + 1)
    seen[0] = 0
    keep = np.flatnonzero(seen >= max(min_voxels, min_fraction * seen.max()))
    if not len(keep):
        raise NothingSeen(f"only specks seen: the largest part holds {seen.max()} surface voxels of "
                          f"{volume.voxel * 1e3:g} mm (< {min_voxels})")
    chosen = np.zeros(n + 1, bool)
    chosen[keep] = True
    kept = chosen[labels]
    # the kept parts' bounding box, a voxel of outside around it
    nz = [np.flatnonzero(kept.any(axis=tuple(a for a in range(3) if a != ax))) for ax in range(3)]
    lo = np.array([max(x[0] - 1, 0) for x in nz])
    hi = np.array([min(x[-1] + 2, s) for x, s in zip(nz, volume.shape)])
    box = tuple(slice(a, b) for a, b in zip(lo, hi))
    kept = _filled(kept[box])                                 # and the voids inside them (noise)
    shut = np.zeros_like(kept)
    if close_holes:       # the pinholes the noise leaves through thin walls: a closing, adding only
        shut = ndimage.binary_closing(np.pad(kept, 2), np.ones((3, 3, 3), bool))[2:-2, 2:-2, 2:-2] & ~kept
        kept |= shut
    core = np.where(kept, np.minimum(field[box], np.float32(-1e-3)), np.maximum(field[box], np.float32(1e-3)))
    if shut.any():                        # inside, no deeper than the floor's half-space there
        z = volume.lower[2] + (lo[2] + np.arange(core.shape[2]) + 0.5) * volume.voxel
        deep = np.broadcast_to(np.maximum(np.float32(-0.2), volume.floor_term(z))[None, None, :], core.shape)
        core[shut] = deep[shut]
    h = volume.voxel
    corner = volume.lower + lo * h                              # the crop's lower corner (world)
    f, origin = _padded(core, volume, corner, h)
    for attempt in range(repairs + 1):
        v, faces = _marched(f, h, origin, min_fraction)
        if len(faces) <= max_faces:
            v, faces = _merged(v, faces)
            bad = _defect_points(v, faces)
            if not len(bad):
                return v, faces
        else:
            v, faces, bad = _decimated(v, faces, max_faces)
            if not len(bad):
                return v, faces
        if attempt + 1 < repairs:            # smooth the field around the defects, wider each time
            near = np.zeros(f.shape, bool)
            i = np.clip(np.round((bad - origin) / h).astype(np.int64), 0, np.array(f.shape) - 1)
            near[i[:, 0], i[:, 1], i[:, 2]] = True
            near = ndimage.maximum_filter(near.view(np.uint8), size=2 * (3 + 2 * attempt) + 1) > 0
            g = ndimage.gaussian_filter(f, 1.0, mode="nearest", truncate=2.0)
            f = np.where(near, g, f)
        elif attempt < repairs:              # the last resort: voxels twice as big, inside where any is
            core = np.pad(core, [(0, n % 2) for n in core.shape], mode="edge")
            core = core.reshape(core.shape[0] // 2, 2, core.shape[1] // 2, 2, core.shape[2] // 2, 2).min(axis=(1, 3, 5))
            h = 2 * h
            f, origin = _padded(core, volume, corner, h)
    raise ObjmodError("objmod::not_watertight", f"the surface of {len(faces)} triangles stays open at "
                      f"{len(bad)} edges after {repairs} repairs (decimated to {max_faces})")


def _padded(core: np.ndarray, volume: Volume, corner, h: float):
    """The field with a layer of outside around it (the one below on the floor's half-space: the
    bottom exactly on it), and the world position of its first voxel's centre."""
    f = np.pad(core, 1, constant_values=np.float32(1.0))
    if volume.floor is not None:
        f[:, :, 0] = max(1e-3, float(volume.floor_term(corner[2] - 0.5 * h)))
    return f, np.asarray(corner, float) + (-1 + 0.5) * h


def _filled(inside: np.ndarray) -> np.ndarray:
    """The mask with its voids filled: the outside parts (6-connected) that do not reach the border."""
    out, n = ndimage.label(~inside)
    border = np.unique(np.concatenate([out[[0, -1]].ravel(), out[:, [0, -1]].ravel(), out[:, :, [0, -1]].ravel()]))
    reach = np.zeros(n + 1, bool)
    reach[border] = True
    return inside | ~reach[out]


def _marched(f: np.ndarray, h: float, origin, min_fraction: float):
    """Marching cubes (Lewiner) of the padded field, world frame, outward; without specks."""
    v, faces, _, _ = marching_cubes(f, level=0.0, spacing=(h, h, h), allow_degenerate=False)
    v, faces = _without_specks(v + origin, faces.astype(np.int64), min_fraction)
    return v, faces


def _without_specks(v: np.ndarray, f: np.ndarray, fraction: float):
    """The connected parts of the mesh (sharing vertices) enclosing at least `fraction` of the largest
    one's volume, oriented outward; unused vertices dropped."""
    edges = np.concatenate([f[:, :2], f[:, 1:]])
    n, label = connected_components(coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])),
                                               shape=(len(v), len(v))), directed=False)
    part = label[f[:, 0]]
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    vol = np.bincount(part, np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0, minlength=n)
    if vol.sum() < 0:
        f, vol = f[:, ::-1], -vol
    f = f[np.abs(vol)[part] >= fraction * np.abs(vol).max()]
    used = np.zeros(len(v), bool)
    used[f] = True
    index = np.cumsum(used) - 1
    return v[used], index[f]


def _defect_points(v, f) -> np.ndarray:
    """The end points of the edges not shared by exactly two triangles."""
    e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, inv, cnt = np.unique(e[:, 0] * len(v) + e[:, 1], return_inverse=True, return_counts=True)
    return np.asarray(v)[np.unique(e[cnt[inv.ravel()] != 2])]


def _merged(v, f):
    """The mesh as trimesh processes it (coincident vertices merged, as the model's check does)."""
    m = trimesh.Trimesh(v, f, process=True)
    return np.asarray(m.vertices, float), np.asarray(m.faces, np.int64)


def _decimated(v: np.ndarray, f: np.ndarray, max_faces: int):
    """(vertices, faces, defect points) of the mesh decimated to at most max_faces with
    fast_simplification (quadric edge collapse): the pairs of coincident triangles a collapse may
    leave (a fold) are dropped, with any speck they cut off; the gentler of two collapses is kept
    when both open the surface (its defects returned, none when closed and manifold)."""
    best = None
    for agg in (7.0, 4.0):
        dv, df = fast_simplification.simplify(v, f.astype(np.int32), target_count=int(max_faces), agg=agg)
        r = np.sort(np.asarray(df, np.int64), 1)
        _, inv, cnt = np.unique((r[:, 0] * len(dv) + r[:, 1]) * len(dv) + r[:, 2], return_inverse=True,
                                return_counts=True)
        dv, df = _without_specks(np.asarray(dv, float), np.asarray(df, np.int64)[cnt[inv.ravel()] == 1], 1e-3)
        dv, df = _merged(dv, df)
        bad = _defect_points(dv, df)
        if not len(bad) and not trimesh.Trimesh(dv, df, process=False).is_winding_consistent:   # pragma: no cover
            bad = dv[:1]
        if len(df) <= max_faces and not len(bad):
            return dv, df, bad
        if best is None or len(bad) < len(best[2]):
            best = (dv, df, bad if len(df) <= max_faces else dv[:1])
    return best
