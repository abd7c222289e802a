"""ObjMod's declared input limits, checked before any work: what a request may ask of the world
model (issue 14). A request beyond them is refused with a named exception and nothing changes:
`genom::bad_input` for a malformed value, `objmod::too_large` for a mesh too big to load.

The mesh limits are module parameters (`max_faces`, `max_file_bytes`); the others are declared
here. A mesh file is refused by its size before it is read, and a binary STL by the triangle
count of its header, so a huge file costs nothing.
"""
from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass

import numpy as np

from imap_core.poses import position_problem, quaternion_problem   # WORKSPACE, QUAT_TOL: shared with gP

from .errors import ObjmodError

MAX_EXTENT = 50.0                  # m: no vertex of an (scaled) object farther from its frame
BOX_SIZE = (1e-3, 20.0)            # m: each side of a `box:` source
SCALE = (1e-3, 100.0)              # a mesh's scale factor (0: 1)
DENSITY = 1e5                      # kg/m^3 at most (osmium is 22,590; 0: the default)
ID = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}")   # object ids: 1-64 of these, no spaces
MAX_SOURCE = 4096                  # characters of a source (a path) or a scene path


@dataclass(frozen=True)
class Limits:
    """The mesh limits (module parameters)."""

    max_faces: int = 500_000
    max_file_bytes: int = 32 << 20     # 32 MiB: a 500k-face binary STL is 25 MB

    @property
    def max_vertices(self) -> int:
        return self.max_faces          # a closed mesh has about half as many vertices as faces


def bad(detail: str) -> ObjmodError:
    return ObjmodError("genom::bad_input", detail)


def check_id(id: str) -> None:
    if not id:
        raise bad("no object id")
    if not ID.fullmatch(id):
        raise bad(f"object id {id[:80]!r}: 1 to 64 characters among letters, digits, '_', '.', '-' "
                  "(not starting with '.' or '-')")


def check_text(what: str, text: str) -> None:
    if len(text) > MAX_SOURCE or "\0" in text:
        raise bad(f"{what} longer than {MAX_SOURCE} characters or holding a NUL")


def check_position(xyz, what: str = "position") -> None:
    why = position_problem(xyz)
    if why:
        raise bad(f"{what} {why}")


def check_pose(pose, what: str = "pose") -> None:
    """A geometry_msgs Pose: its position in the workspace, its orientation a unit quaternion."""
    p, q = pose.position, pose.orientation
    check_position((p.x, p.y, p.z), f"{what} position")
    why = quaternion_problem((q.x, q.y, q.z, q.w), zero_is_identity=False)
    if why:
        raise bad(f"{what} orientation {why}")


def check_scale_density(scale: float, density: float) -> None:
    if scale != 0 and not SCALE[0] <= scale <= SCALE[1]:
        raise bad(f"scale {scale} not in [{SCALE[0]:g}, {SCALE[1]:g}] (0: 1)")
    if not 0 <= density <= DENSITY:
        raise bad(f"density {density} not in [0, {DENSITY:g}] kg/m^3 (0: the default)")


def check_box(source: str, size) -> None:
    if len(size) != 3 or not all(BOX_SIZE[0] <= s <= BOX_SIZE[1] for s in size):
        raise bad(f"{source!r}: a box needs three sizes in [{BOX_SIZE[0]:g}, {BOX_SIZE[1]:g}] m "
                  "(box:sx,sy,sz)")


def too_large(source: str, detail: str) -> ObjmodError:
    return ObjmodError("objmod::too_large", f"{source!r}: {detail}")


def check_file(source: str, path: str, limits: Limits) -> None:
    """Before reading a mesh file: its size in bytes, and a binary STL's triangle count."""
    size = os.path.getsize(path)
    if size > limits.max_file_bytes:
        raise too_large(source, f"{size} bytes > max_file_bytes {limits.max_file_bytes}")
    if path.lower().endswith(".stl") and size >= 84:
        with open(path, "rb") as f:
            head = f.read(84)
        (n,) = struct.unpack("<I", head[80:84])
        if size == 84 + 50 * n and n > limits.max_faces:   # a binary STL: n triangles
            raise too_large(source, f"{n} triangles > max_faces {limits.max_faces}")


def check_counts(source: str, vertices: np.ndarray, faces: np.ndarray, limits: Limits) -> None:
    if len(faces) > limits.max_faces or len(vertices) > limits.max_vertices:
        raise too_large(source, f"{len(vertices)} vertices, {len(faces)} triangles > "
                        f"max_faces {limits.max_faces}")


def check_extent(source: str, vertices: np.ndarray) -> None:
    """Finite coordinates within MAX_EXTENT of the object frame (after scaling)."""
    if len(vertices) and not np.all(np.abs(vertices) <= MAX_EXTENT):   # False for NaN too
        raise bad(f"{source!r}: vertices must be finite and within {MAX_EXTENT:g} m of the object frame")


# model_from_views (from_views.py): the region and its volume
MAX_REGION = 2.0                   # m, a side of the region's box
VOXEL_RANGE = (0.001, 0.05)        # m
MAX_VOXELS = 16_000_000            # of the fusion volume (~0.4 GB of float arrays at most)
MAX_VIEWS = 64


def check_views_request(r) -> None:
    """Bounds of /objmod/model_from_views before any motion: a hostile region or voxel cannot make
    the activity allocate without bound or take forever."""
    check_id(r.id)
    check_text("support", r.support)
    check_position([r.point.x, r.point.y, r.point.z], "point")
    size = np.array([r.size.x, r.size.y, r.size.z], float)
    if not np.all(np.isfinite(size)) or np.any(size < 0) or np.any(size > MAX_REGION):
        raise bad(f"size {size.tolist()} must be finite, in [0, {MAX_REGION:g}] m (0: the default)")
    if not (r.voxel == 0 or VOXEL_RANGE[0] <= r.voxel <= VOXEL_RANGE[1]):
        raise bad(f"voxel {r.voxel} must be 0 (chosen from the region) or in [{VOXEL_RANGE[0]:g}, {VOXEL_RANGE[1]:g}] m")
    if r.voxel and np.prod(np.ceil(np.where(size > 0, size, 0.3) / r.voxel)) > MAX_VOXELS:
        raise bad(f"a {size.tolist()} m region at {r.voxel:g} m voxels is over {MAX_VOXELS} voxels")
    if not (0 <= r.coverage <= 1):
        raise bad(f"coverage {r.coverage} must be in [0, 1] (0: the default)")
    if r.views > MAX_VIEWS or r.max_views > MAX_VIEWS:
        raise bad(f"views {r.views} and max_views {r.max_views} must be at most {MAX_VIEWS}")
    check_scale_density(1.0, r.density)
