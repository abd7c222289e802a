"""Approximate convex decomposition (thesis 4.4, Alg. 13-14, after Lien and Amato [Lien 05]).

The polyhedron is cut at its most significant notch until every part is lambda-approximate
convex (concavity <= lambda):

- notches (4.4): the reflex edges, where two facets meet with an internal angle above 180 deg;
- concavity (4.4.1): bridges are the convex hull's facets off the surface, pockets the surface
  under them. Points sampled on the hull are cast along its inward normal (embree rays): where a
  ray first meets the surface is a pocket point, the ray's length its distance to the bridge (the
  straight line of Fig. 4.7b); a ray that meets nothing crosses a hole: its pocket point is the
  surface nearest the middle of its crossing, at the lesser of that distance and half the crossing. Each notch gets the largest distance among the pocket points nearest to it, and the
  part's concavity is the largest of all;
- cutting plane (4.4.2): planes through the worst notch (the planes of its two facets, and a fan
  of planes about the notch edge), the one of smallest cross-section area chosen; the area is
  the sum of the triangles from the notch to each facet's section edge (all planes and facets at
  once);
- partition (4.4.3, Alg. 14): manifold3d's exact plane split, the cross section triangulated into
  both sides, each side split into its connected pieces: closed, watertight parts.
"""
from __future__ import annotations

import heapq
import itertools

import manifold3d
import numpy as np
import trimesh
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from imap_core.raycast import Caster

SAMPLES = 3000          # points sampled on the hull per part (plus its facet centres)
FAN = 12                # planes about the notch edge, besides its two facets' planes
MIN_ANGLE = np.radians(1.0)   # dihedral angles below this are tessellation, not notches
TRIES = 4               # notches tried, worst first, when a notch has no cut
DEEP = 256              # pocket points (of the deeper half) whose notch is found by sight
SEEN = 16               # the nearest notches each of them looks at
MAX_PARTS = 32          # a bound on the recursion (each cut adds at least one part)
CHIP = 0.5             # a cut leaving less than CHIP x area^1.5 on one side only chips a sliver off
AROUND = trimesh.creation.icosphere(1).vertices   # 42 directions to find the nearest wall
HOLE_SAMPLES = 400      # hull points over a hole at most (each casts the 42)
MIN_PIECE = 1e-4        # of the object's volume: pieces below this are cut-offs, dropped
SMALLEST = 0.02         # of the object's volume: smaller parts are not components (graspable)...
MIN_LENGTH = 0.04       # m: ...unless, merged with the small parts they touch, they are this long


def pocket_points(mesh: trimesh.Trimesh, samples: int = SAMPLES, seed: int = 0, outside: bool = False,
                  caster: Caster | None = None):
    """(points, depth): pocket points of `mesh` and their distance to the bridge above them (m),
    from rays cast along the convex hull's inward normals (4.4.1); depth ~0 where the hull lies on
    the surface. `outside`: also (P, 3) points just off each pocket point on the side its ray came
    from (out of the material: where paths to its notch start)."""
    hull = mesh.convex_hull
    points, face = trimesh.sample.sample_surface(hull, samples, seed=seed)
    big = np.flatnonzero(hull.area_faces > 1e-4 * hull.area)          # not slivers (normals unsure)
    points = np.concatenate([points, hull.triangles_center[big]])
    inward = -hull.face_normals[np.concatenate([face, big])]
    eps = 1e-4 * float(mesh.scale)                    # start outside, beyond float32 rounding
    caster = Caster(mesh) if caster is None else caster
    hit, pocket, _, depth = caster.first(points - eps * inward, inward)
    holes = np.flatnonzero(~hit)
    if len(holes) > HOLE_SAMPLES:   # (HOLE_SAMPLES of them, evenly drawn: the others left out)
        keep = np.sort(np.concatenate([np.flatnonzero(hit), np.random.default_rng(seed).choice(holes, HOLE_SAMPLES, False)]))
        points, inward, hit, pocket, depth = points[keep], inward[keep], hit[keep], pocket[keep], depth[keep]
    depth = depth - eps
    far = ~hit                      # through a hole: midway across the hull, or nearer a wall
    if far.any():
        _, _, _, across = Caster(hull).first(points[far] + eps * inward[far], inward[far])
        mid = points[far] + np.where(np.isfinite(across), across / 2, 0.0)[:, None] * inward[far]
        m = len(mid)                                  # the nearest wall: rays all around
        _, at, _, dist = caster.first(np.repeat(mid, len(AROUND), 0), np.tile(AROUND, (m, 1)))
        dist, at = dist.reshape(m, -1), at.reshape(m, -1, 3)
        k = dist.argmin(1)
        wall = dist[np.arange(m), k]
        pocket[far] = np.where(np.isfinite(wall)[:, None], at[np.arange(m), k], mid)
        depth[far] = np.minimum(np.where(np.isfinite(across), across / 2, 0.0), wall)
    if not outside:
        return pocket, np.maximum(depth, 0.0)
    back = -inward
    if far.any():
        back[far] = np.where(np.isfinite(wall)[:, None], -AROUND[k], 0.0)
    return pocket, np.maximum(depth, 0.0), pocket + 10 * eps * back


def concavity(mesh: trimesh.Trimesh, samples: int = SAMPLES, seed: int = 0) -> float:
    """Section 4.4.1: the largest distance of a pocket point to its bridge (m); 0 when convex."""
    return float(pocket_points(mesh, samples, seed)[1].max())


def notches(mesh: trimesh.Trimesh, min_angle: float = MIN_ANGLE):
    """The reflex edges (4.4, Fig. 4.6): (E, 2) vertex indices and (E, 2) their two facets."""
    tol = 1e-9 * max(float(mesh.scale), 1e-9)
    reflex = (mesh.face_adjacency_projections > tol) & (mesh.face_adjacency_angles > min_angle)
    return mesh.face_adjacency_edges[reflex], mesh.face_adjacency[reflex]


def worst_notches(mesh: trimesh.Trimesh, samples: int = SAMPLES, seed: int = 0, count: int = TRIES):
    """(the part's concavity, the `count` worst notches as [(edge (2,), facets (2,))], worst
    first, those whose concavity exceeds half the part's only): no notch when convex.

    A notch's concavity is the largest depth of the pocket points that are nearest to it among the
    notches they see (pocket_points' outside points to the notch's, a straight path outside the
    material: embree rays), so that the floor of a cup is the inner corner's, not the foot ring's
    under it, 5 mm away through the bottom."""
    caster = Caster(mesh)
    pocket, depth, off = pocket_points(mesh, samples, seed, outside=True, caster=caster)
    edges, faces = notches(mesh)
    if not len(edges):
        return float(depth.max()), []
    mids = mesh.vertices[edges].mean(1)
    deep = np.flatnonzero(depth > depth.max() / 2)            # the points that can make a worst notch
    if len(deep) > DEEP:                                      # the deepest, and others evenly drawn
        rest = np.delete(deep, depth[deep].argmax())
        deep = np.append(deep[depth[deep].argmax()], np.random.default_rng(seed).choice(rest, DEEP - 1, False))
    nearest = _nearest_seen(caster, off[deep], mids, mesh.face_normals[faces].sum(1))
    if (nearest < 0).all():                                   # none sees one: the nearest then
        nearest = cKDTree(mids).query(pocket[deep])[1]
    deep, nearest = deep[nearest >= 0], nearest[nearest >= 0]
    score = np.zeros(len(edges))
    np.maximum.at(score, nearest, depth[deep])
    order = np.argsort(-score)[:count]
    order = order[score[order] > score[order[0]] / 2]
    return float(score[order[0]]), [(edges[k], faces[k]) for k in order]


def _nearest_seen(caster, origins, mids, outward, k: int = SEEN) -> np.ndarray:
    """(P,) for each point of `origins` the nearest of its `k` nearest notches (midpoints `mids`,
    facets' normal sums `outward`) reached by a straight path that meets no facet; -1 if none is."""
    k = min(k, len(mids))
    idx = cKDTree(mids).query(origins, k=k)[1].reshape(len(origins), k)
    eps = 1e-3 * float(caster.mesh.scale)
    ends = mids[idx] + eps * outward[idx] / np.linalg.norm(outward[idx], axis=-1, keepdims=True)
    seg = ends - origins[:, None]
    length = np.linalg.norm(seg, axis=-1)
    hit, _, _, at = caster.first(np.repeat(origins, k, 0), (seg / length[..., None]).reshape(-1, 3))
    seen = ~(hit & (at < length.ravel())).reshape(length.shape)
    return np.where(seen.any(1), idx[np.arange(len(idx)), seen.argmax(1)], -1)


def cutting_planes(mesh: trimesh.Trimesh, edge, faces, fan: int = FAN) -> np.ndarray:
    """(K, 3) unit normals of the candidate planes through the notch edge (4.4.2): its two
    facets' planes and `fan` planes about the edge."""
    a, b = mesh.vertices[edge]
    e = (b - a) / np.linalg.norm(b - a)
    u = np.cross(e, mesh.face_normals[faces[0]])
    u /= np.linalg.norm(u)
    v = np.cross(e, u)
    theta = np.pi * np.arange(fan) / fan
    return np.concatenate([mesh.face_normals[faces], np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v])


def sections(mesh: trimesh.Trimesh, normals: np.ndarray, point) -> tuple[np.ndarray, np.ndarray]:
    """(K,) cross-section areas of the planes (normals, through `point`) and (K,) the volumes on
    their positive side (4.4.2). Each facet the plane crosses gives an edge e_i, oriented by the
    facet's winding; the triangles from `point` to the edges sum to the section's area (holes
    subtract). The volume is the divergence theorem's sum over the facets' parts above the plane
    (the section, through `point`, adds nothing)."""
    d = (mesh.vertices - point) @ normals.T                          # (V, K)
    tol = 1e-6 * float(mesh.scale)                    # float32 vertices (manifold3d) lie on it too
    d = np.where(np.abs(d) < tol, -tol, d)            # on the plane: below (with a facet whose plane it is)
    d0 = d[mesh.faces]                                                # (F, 3, K)
    height = np.einsum("fj,fj->f", mesh.vertices[mesh.faces[:, 0]], mesh.face_normals) - \
        mesh.face_normals @ np.asarray(point, float)                  # the facet's plane from `point`
    above = (d0 > 0).all(1).astype(float)                             # (F, K) the facets' share above
    crossed = np.flatnonzero(((d0 > 0).any(1) & (d0 < 0).any(1)).any(1))   # a few rows of facets
    tri = mesh.vertices[mesh.faces[crossed]] - point                  # (C, 3, 3)
    d0 = d0[crossed]
    d1, d2 = d0[:, [1, 2, 0]], d0[:, [2, 0, 1]]
    down, up = (d0 > 0) & (d1 < 0), (d0 < 0) & (d1 > 0)              # crossing edges
    t = np.where(down | up, d0 / np.where(down | up, d0 - d1, 1.0), 0.0)
    p = tri[:, :, None, :] + t[..., None] * (tri[:, [1, 2, 0]][:, :, None, :] - tri[:, :, None, :])
    p_down = np.einsum("fekj,fek->fkj", p, down)                      # (C, K, 3)
    p_up = np.einsum("fekj,fek->fkj", p, up)
    area = np.abs(0.5 * np.einsum("fki,ki->k", np.cross(p_down, p_up), normals))
    lone_up = (d0 > 0) & (d1 < 0) & (d2 < 0)
    lone_down = (d0 < 0) & (d1 > 0) & (d2 > 0)
    alone = d0 ** 2 / np.where(lone_up | lone_down, (d0 - d1) * (d0 - d2), 1.0)  # its corner's share
    above[crossed] += (lone_up * alone).sum(1) + (lone_down * (1 - alone)).sum(1)
    volume = np.einsum("f,f,fk->k", height, mesh.area_faces, above) / 3
    return area, volume


def _manifold(mesh: trimesh.Trimesh) -> manifold3d.Manifold:
    return manifold3d.Manifold(manifold3d.Mesh(vert_properties=np.asarray(mesh.vertices, np.float32),
                                               tri_verts=np.asarray(mesh.faces, np.uint32)))


def _trimesh(solid: manifold3d.Manifold) -> trimesh.Trimesh:
    m = solid.to_mesh()
    return trimesh.Trimesh(np.asarray(m.vert_properties[:, :3], float), np.asarray(m.tri_verts, np.int64),
                           process=False)


def split(mesh: trimesh.Trimesh, normal, point, floor: float = 0.0) -> list[trimesh.Trimesh]:
    """Alg. 14: the closed pieces of `mesh` on both sides of the plane (normal, point), each
    cross section triangulated into both; pieces smaller than `floor` (m^3) dropped."""
    offset = float(np.dot(normal, point)) + 1e-6 * float(mesh.scale)   # a facet on the plane stays below
    sides = _manifold(mesh).split_by_plane(tuple(float(x) for x in normal), offset)
    pieces = [_trimesh(p) for side in sides for p in side.decompose()]
    return [p for p in pieces if p.volume > floor]


def _cut(part, edge, faces, floor) -> list[trimesh.Trimesh]:
    """4.4.2-4.4.3: the pieces of the smallest cut through the notch that cuts more than a chip
    (the smaller side above CHIP x area^1.5), or [] if none does."""
    normals = cutting_planes(part, edge, faces)
    point = part.vertices[edge].mean(0)
    area, above = sections(part, normals, point)
    smaller = np.minimum(above, part.volume - above)
    score = np.where((smaller > floor) & (smaller > CHIP * area ** 1.5), area, np.inf)
    for k in np.argsort(score)[:np.isfinite(score).sum()]:
        pieces = split(part, normals[k], point, floor)
        if len(pieces) >= 2:
            return pieces
    return []


def merged(parts: list[trimesh.Trimesh]) -> list[trimesh.Trimesh]:
    """The parts that touch (a cut's section: shared vertices) united into one closed mesh each
    (manifold3d), largest first: the pieces of a handle cut up by its own curvature, whole again."""
    if len(parts) < 2:
        return list(parts)
    tol = 1e-6 * max(float(p.scale) for p in parts)
    trees = [cKDTree(p.vertices) for p in parts]
    touch = np.zeros((len(parts), len(parts)), bool)
    for i, j in itertools.combinations(range(len(parts)), 2):
        touch[i, j] = np.all(parts[i].bounds[0] <= parts[j].bounds[1] + tol) and \
            np.all(parts[j].bounds[0] <= parts[i].bounds[1] + tol) and \
            trees[i].query(parts[j].vertices, distance_upper_bound=tol)[0].min() <= tol
    _, group = connected_components(touch, directed=False)
    out = []
    for g in np.unique(group):
        members = [p for p, k in zip(parts, group) if k == g]
        out.append(members[0] if len(members) == 1 else _trimesh(manifold3d.Manifold.batch_boolean(
            [_manifold(m) for m in members], manifold3d.OpType.Add)))
    return sorted(out, key=lambda p: -p.volume)


def graspable(parts: list[trimesh.Trimesh], volume: float, smallest: float = SMALLEST,
              min_length: float = MIN_LENGTH) -> list[trimesh.Trimesh]:
    """The components a hand may take, largest first: the parts of at least `smallest` of the
    object's `volume` ("small and less interesting" below, thesis 4.5), and the smaller ones that
    touch merged (merged) when that is `min_length` long (m): a handle cut up by its own curvature."""
    small = [p for p in parts if p.volume < smallest * volume]
    big = [p for p in parts if p.volume >= smallest * volume]
    return sorted(big + [g for g in merged(small) if g.extents.max() >= min_length], key=lambda p: -p.volume)


def decompose(mesh: trimesh.Trimesh, threshold: float = 0.05, max_parts: int = MAX_PARTS,
              samples: int = SAMPLES, seed: int = 0) -> tuple[list[trimesh.Trimesh], float]:
    """Alg. 13, repeated: lambda-approximate convex parts of a closed mesh, largest first, and
    the largest concavity left among them (m). The part of largest concavity is cut first, so that
    the `max_parts` bound leaves the shallowest pockets.

    lambda = threshold x the object's size (its bounding-box diagonal). The default 0.05 (5 %,
    about 1 cm on a mug, 2 cm on the Fig. 4.11 bottle) is under the notches that matter for a
    grasp: a bottle's shoulder (4 cm below its hull), a handle's hole (> 1.5 cm), the inner corner
    of an L or a T, the tessellation of a curved wall staying a few millimetres from its hull; a
    gripper's fingertip (R_f = 1 cm) could not tell a shallower pocket from a flat facet."""
    lam = threshold * float(np.linalg.norm(mesh.extents))
    floor = MIN_PIECE * float(mesh.volume)
    todo, done, left = [], [], 0.0     # todo: a heap of (-concavity, order made, part, its worst notches)
    made = itertools.count()

    def add(part):
        value, worst = worst_notches(part, samples, seed)
        heapq.heappush(todo, (-value, next(made), part, worst))

    add(mesh)
    while todo:
        value, _, part, worst = heapq.heappop(todo)
        value, pieces = -value, []
        if value > lam and len(done) + len(todo) + 1 < max_parts:
            for edge, faces in worst:
                pieces = _cut(part, edge, faces, floor)
                if len(pieces) >= 2:
                    break
        if len(pieces) < 2:
            done.append(part)
            left = max(left, value)
            continue
        for p in pieces:
            add(p)
    return sorted(done, key=lambda p: -p.volume), left
