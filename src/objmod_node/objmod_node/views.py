"""The next best view (thesis 5.2.3, Fig. 5.4: the NBV module chooses the camera's next position on
a discrete semi-sphere around the object, where it sees the most of what is still unknown).

- cells: the semi-sphere's cells, rings of elevation and azimuth and the top;
- look_at: the camera's optical frame at a cell, looking at the centre;
- gain: per cell, the unknown surface it would see: the frontier voxels of the volume (unknown
  voxels next to free ones, near the seen surface: tsdf.Volume.surface_and_frontier) inside its
  frustum whose line of sight to the cell crosses no occupied voxel (nor one seen behind a surface),
  with something behind them to return the light, and that no view taken looked at from about there;
- next_best: the cell of most gain not yet taken nor refused (None when none would see more).

The caller's loop: i = next_best(volume, cells, k, taken, refused); pose = look_at(cells[i], centre);
volume.integrate(depth, k, true pose); until enough views or volume.coverage() is high; then
surface.closed_surface(volume).
"""
from __future__ import annotations

import numpy as np

from .tsdf import NEAR, Volume, _dilate6

FAR = 2.0            # m, farther frontier voxels are not counted
REPEAT_COS = np.cos(np.radians(20.0))   # a frontier voxel seen from within 20 degrees of a view taken: not new
NO_RETURN_WORTH = 0.25   # what a frontier voxel with nothing known behind it counts
FAR_WORTH = 0.05     # what a frontier voxel far from the seen surface counts (the near ones: 1)


def cells(centre, radius: float, elevations=(20.0, 45.0, 70.0), azimuths=(8, 8, 4), top: bool = True,
          azimuth0: float = 0.0) -> np.ndarray:
    """(N, 3) camera positions on the semi-sphere of `radius` about `centre` (world, m): a ring of
    azimuths[i] cells at each elevation (degrees above the horizontal; every other ring turned by half
    a step so that the rings interleave), and the top cell; ring by ring, from `azimuth0` (degrees
    from world +x)."""
    c = np.asarray(centre, float).reshape(3)
    if not radius > 0:
        raise ValueError(f"radius {radius} <= 0")
    if len(elevations) != len(azimuths):
        raise ValueError(f"{len(elevations)} elevations for {len(azimuths)} azimuth counts")
    out = []
    for i, (e, n) in enumerate(zip(elevations, azimuths)):
        a = np.radians(azimuth0) + (np.arange(int(n)) + 0.5 * (i % 2)) * 2 * np.pi / int(n)
        e = np.radians(e)
        out.append(np.column_stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.full(len(a), np.sin(e))]))
    if top:
        out.append([[0.0, 0.0, 1.0]])
    return c + radius * np.vstack(out)


def look_at(position, target, roll: float = 0.0) -> np.ndarray:
    """The 4x4 optical frame (REP 103: z forward, x right, y down) of a camera at `position` looking at
    `target`: z towards the target, the image's down as close to world -z as can be (world -x when
    looking straight down or up), then turned by `roll` (rad) about z."""
    p = np.asarray(position, float).reshape(3)
    z = np.asarray(target, float).reshape(3) - p
    n = np.linalg.norm(z)
    if not n > 1e-9:
        raise ValueError("the camera's position is its target")
    z /= n
    y = np.array([0.0, 0.0, -1.0]) - z * -z[2]
    if np.linalg.norm(y) < 1e-6:
        y = np.array([-1.0, 0.0, 0.0]) - z * -z[0]
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    c, s = np.cos(roll), np.sin(roll)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1] = c * x + s * y, -s * x + c * y
    pose[:3, 2], pose[:3, 3] = z, p
    return pose


def sphere_centre(positions) -> np.ndarray | None:
    """The centre of the sphere through the cells (least squares), None if they do not fix one."""
    p = np.asarray(positions, float).reshape(-1, 3)
    if len(p) < 4:
        return None
    A = np.column_stack([2 * p, np.ones(len(p))])
    sol, _, rank, _ = np.linalg.lstsq(A, (p ** 2).sum(1), rcond=None)
    return sol[:3] if rank == 4 else None


def _target(volume: Volume, positions, target):
    if target is not None:
        return np.asarray(target, float).reshape(3)
    c = sphere_centre(positions)
    return c if c is not None else (volume.lower + volume.region_upper) / 2


def gain(volume: Volume, positions, k, target=None, roll: float = 0.0, max_targets: int = 1500,
         unknown_blocks: bool = True, seed: int = 0) -> np.ndarray:
    """(N,) the unknown surface each cell would see (thesis 5.2.3, the NBV module's measure): the
    number of frontier voxels (those near the seen surface, Volume.surface_and_frontier; the others
    count FAR_WORTH) inside its frustum (the camera looking at `target`, default the centre of the
    cells' sphere, with `roll`) whose line of sight to the cell is not blocked, and behind which
    something would return the light (the seen surface or the support under the region; else they
    count NO_RETURN_WORTH: a ray into the void tells nothing), and that no view taken had in sight
    from within 20 degrees of the cell's direction (that view told what it could: a view repeated
    sees nothing new, a grazing edge or a dropout no better). The lines are marched a voxel a step
    through the occupied voxels (and the unknown ones seen behind a surface: `unknown_blocks`, what
    the object may fill), from the voxel next to the frontier one; at most `max_targets` frontier
    voxels are marched (an even sample, the counts scaled back)."""
    positions = np.asarray(positions, float).reshape(-1, 3)
    out = np.zeros(len(positions))
    if not len(positions):
        return out
    free, occupied, unknown = volume.states()
    _, near = volume.surface_and_frontier()
    frontier = unknown & _dilate6(free)
    idx = np.argwhere(frontier)
    if not len(idx):
        return out
    scale = 1.0
    if len(idx) > max_targets:
        pick = np.random.default_rng(seed).choice(len(idx), max_targets, replace=False)
        scale = len(idx) / max_targets
        idx = idx[np.sort(pick)]
    worth = np.where(near[idx[:, 0], idx[:, 1], idx[:, 2]], 1.0, FAR_WORTH)
    pts = volume.lower + (idx + 0.5) * volume.voxel
    sight = _Grid(volume, occupied | (unknown & volume.hidden_unknown()) if unknown_blocks else occupied)
    back = _Grid(volume, occupied)
    floor = volume.lower[2] if volume.floor is None else volume.floor
    centre = _target(volume, positions, target)
    past = np.asarray(volume.cameras, float).reshape(-1, 3)
    for i, p in enumerate(positions):
        cam = look_at(p, centre, roll)
        q = (pts - p) @ cam[:3, :3]
        zc = q[:, 2]
        ok = (zc > NEAR) & (zc < FAR)
        zs = np.where(ok, zc, 1.0)
        u = k.fx * q[:, 0] / zs + k.cx
        v = k.fy * q[:, 1] / zs + k.cy
        ok &= (u > -0.5) & (u < k.width - 0.5) & (v > -0.5) & (v < k.height - 0.5)
        if not ok.any():
            continue
        start = pts[ok]
        d = p - start
        length = np.linalg.norm(d, axis=1)
        d /= length[:, None]
        seen = ~sight.hit(start, d, length)
        if len(past):             # looked at from about there already: that view told what it could
            to = past[None, :, :] - start[:, None, :]
            to /= np.linalg.norm(to, axis=2, keepdims=True)
            seen &= ~(np.einsum("ijk,ik->ij", to, d) > REPEAT_COS).any(1)
        # what lies behind: the support's plane under the region, or a seen surface
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d[:, 2] > 1e-9, (start[:, 2] - floor) / d[:, 2], np.inf)
        foot = start - t[:, None] * d
        ret = np.all((foot[:, :2] >= volume.lower[:2]) & (foot[:, :2] <= volume.upper[:2]), axis=1)
        rest = np.flatnonzero(seen & ~ret)
        if len(rest):
            ret[rest] = back.hit(start[rest], -d[rest], np.full(len(rest), np.inf))
        out[i] = (worth[ok] * np.where(ret, 1.0, NO_RETURN_WORTH))[seen].sum() * scale
    return out


class _Grid:
    """A boolean grid of the volume's voxels and the lines marched through it, a voxel a step."""

    def __init__(self, volume: Volume, fine: np.ndarray):
        self.shape = np.array(fine.shape)
        self.flat = fine.ravel()
        self.lower, self.upper = volume.lower, volume.upper
        self.step = volume.voxel

    def hit(self, start: np.ndarray, d: np.ndarray, length: np.ndarray) -> np.ndarray:
        """Whether each line from start along unit d, from a voxel on and at most `length` long,
        enters a set voxel before it leaves the grid."""
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (self.lower - start) / d
            t2 = (self.upper - start) / d
        tmax = np.minimum(np.nanmin(np.where(d != 0, np.maximum(t1, t2), np.inf), axis=1), length)
        hit = np.zeros(len(start), bool)
        if not len(start) or not tmax.max() > self.step:
            return hit
        steps = np.arange(self.step, tmax.max(), self.step)
        for c in range(0, len(steps), 24):
            s = steps[c:c + 24]
            j = np.flatnonzero(~hit & (tmax > s[0]))
            if not len(j):
                break
            x = start[j, None, :] + d[j, None, :] * s[None, :, None]                  # (m, 24, 3)
            g = np.floor((x - self.lower) / self.step).astype(np.int64)
            inb = np.all((g >= 0) & (g < self.shape), axis=2) & (s[None, :] < tmax[j, None])
            g = np.clip(g, 0, self.shape - 1)
            on = self.flat[(g[..., 0] * self.shape[1] + g[..., 1]) * self.shape[2] + g[..., 2]] & inb
            hit[j[on.any(1)]] = True
        return hit


def next_best(volume: Volume, positions, k, taken=(), refused=(), target=None, **kw) -> int | None:
    """The index of the cell not yet taken nor refused that sees the most unknown surface (gain; ties
    to the cell farthest from those taken); before any view, the cell nearest 45 degrees of
    elevation; None when no cell is left, or none would see anything unknown."""
    positions = np.asarray(positions, float).reshape(-1, 3)
    skip = set(int(i) for i in taken) | set(int(i) for i in refused)
    cand = np.array([i for i in range(len(positions)) if i not in skip], dtype=np.int64)
    if not len(cand):
        return None
    centre = _target(volume, positions, target)
    if volume.views == 0:
        r = positions[cand] - centre
        elev = np.degrees(np.arctan2(r[:, 2], np.hypot(r[:, 0], r[:, 1])))
        return int(cand[np.argmin(np.abs(elev - 45.0) + 1e-6 * np.arange(len(cand)))])
    g = gain(volume, positions[cand], k, target=centre, **kw)
    if not g.max() > 0:
        return None
    spread = np.zeros(len(cand))
    if len(skip & set(int(i) for i in taken)):
        t = positions[sorted(int(i) for i in taken)]
        spread = np.linalg.norm(positions[cand, None, :] - t[None], axis=2).min(1)
    score = g + 1e-6 * spread / (1.0 + spread.max())
    return int(cand[np.argmax(score)])
