"""The fusion of the wrist camera's depth views into one volume (thesis 5.2.3: ObjMod builds an
object's model from the views the NBV module chose): a truncated signed distance volume after
Curless and Levoy (1996) and KinectFusion (Newcombe et al. 2011), over an axis-aligned region box.

Each voxel holds the running weighted average of the projective signed distance (the measured
depth of the pixel its centre projects to, minus the centre's depth, in units of the truncation and
clipped to [-1, 1]) and the sum of its weights (capped, a moving average beyond); a sample weighs
1 / sigma^2 of the sensor's noise (depth and incidence, from the image). A voxel whose weight is 0
was never seen (unknown); a seen voxel is free when its average is positive (in front of the
surface), occupied otherwise. Samples farther behind the measured surface than `behind` are not
integrated but mark the voxel hidden (what the object may fill), so a thin wall seen from both
sides keeps its two faces. A ray without return far from any return looked into the void: free.

Everything at or below the floor (the support plane's height, world z) counts as outside: the
table is not part of the object and the object's unseen bottom closes against the plane.

The volume is stored in blocks of 4^3 voxels; a view projects the blocks' corners first and
settles whole blocks at once (outside the image, hidden behind every return in their footprint, or
wholly in front of every return in it: free), so only the blocks near a measured surface are
projected voxel by voxel.
"""
from __future__ import annotations

import numpy as np
from scipy import ndimage

B = 4                       # voxels along a block's side
MAX_VOXELS = 3_375_000      # the default voxel keeps the volume within this many voxels
MIN_VOXEL = 0.002           # m, the finest default voxel (the sensor's noise at 0.5 m)
NEAR = 0.05                 # m, the nearest depth a camera measures
NEAR_SURFACE = 5            # voxels: the frontier counted near the seen surface (coverage, gain)
BASE = 0.004                # m above the floor: the object's section carried down to it
VOID = 4                    # pixels: a pixel without return this far from any return looked into the void
VOID_DEPTH = 5.0            # m, ... and its ray is free this far (the sensor's range)
VOID_WEIGHT = 0.5           # ... with this weight
EDGE = 0.01                 # m, a depth jump between neighbouring pixels beyond this is an edge
CHUNK = 1024                # blocks projected voxel by voxel at once


class Volume:
    """A TSDF volume over the box [lower, upper] (world frame, metres; the grid may reach a little
    beyond `upper`, to whole blocks).

    voxel: the voxel side (m); None: from the region, the finest not below 2 mm that keeps the
    volume under MAX_VOXELS (2 mm up to a 0.3 m cube). truncation: the band of the signed distance
    (m, default 3 voxels, at least 4 mm: twice the sensor's noise at 0.5 m). behind: how far behind
    a measured surface a sample is integrated (m, default half the truncation: a wall thinner than
    that, seen from both sides, comes out about that thick). floor: the support
    plane's height (world z), everything at or below it outside; None: no floor. base: the height
    above the floor where the object's section is carried down to it (the support's noise);
    close_bottom: the object's footprint on the floor closed by a voxel-thick bottom. unseen_inside:
    every voxel never seen is inside (else only those seen behind a surface). weight_cap: the
    most weight a voxel gathers (a moving average beyond). settle: a free block seen this many
    times is left alone by later views that see it free again.
    """

    def __init__(self, lower, upper, voxel: float | None = None, truncation: float | None = None,
                 floor: float | None = None, behind: float | None = None, weight_cap: float = 64.0,
                 settle: float = 1.0, base: float = BASE, close_bottom: bool = True,
                 unseen_inside: bool = False):
        lower = np.asarray(lower, float).reshape(3)
        upper = np.asarray(upper, float).reshape(3)
        size = upper - lower
        if not np.all(np.isfinite(size)) or np.any(size <= 0):
            raise ValueError(f"the region box is empty: lower {lower.tolist()}, upper {upper.tolist()}")
        if voxel is None:   # to a tenth of a millimetre
            voxel = max(MIN_VOXEL, np.ceil(float(np.cbrt(np.prod(size) / MAX_VOXELS)) * 1e4 - 1e-6) / 1e4)
        voxel = float(voxel)
        if not voxel > 0:
            raise ValueError(f"voxel {voxel} <= 0")
        n = np.ceil(size / voxel - 1e-9).astype(int)
        nb = np.maximum(1, -(-n // B))
        if np.prod(nb) * B ** 3 > 8 * MAX_VOXELS:
            raise ValueError(f"{np.prod(nb) * B ** 3} voxels of {voxel * 1e3:g} mm: too many for the region "
                             f"{size.round(3).tolist()} m (at most {8 * MAX_VOXELS})")
        self.lower = lower
        self.region_upper = upper
        self.voxel = voxel
        self.blocks = tuple(int(x) for x in nb)              # blocks along x, y, z
        self.shape = tuple(int(x) * B for x in nb)           # voxels along x, y, z
        self.upper = lower + np.array(self.shape) * voxel
        self.truncation = float(truncation) if truncation else max(3 * voxel, 0.004)
        self.behind = float(behind) if behind else self.truncation / 2
        self.floor = None if floor is None else float(floor)
        self.base = float(base)
        self.close_bottom = bool(close_bottom)
        self.unseen_inside = bool(unseen_inside)
        self.weight_cap = float(weight_cap)
        self.settle = float(settle)
        nblocks = int(np.prod(nb))
        self.tsdf = np.ones((nblocks, B ** 3), np.float32)    # per block, per voxel: the average, in truncations
        self.weight = np.zeros((nblocks, B ** 3), np.float32)
        self.hidden = np.zeros((nblocks, B ** 3), bool)        # seen behind a surface (its truncation past)
        self.pure = np.ones(nblocks, bool)                    # every voxel at 1 (free or unknown)
        self.blank = np.ones(nblocks, bool)                   # no voxel seen
        self.settled = np.zeros(nblocks, bool)                # pure, each voxel seen `settle` times
        self.views = 0
        self.cameras = []                                     # the views' camera positions (world)
        self._grids = None
        bi = np.stack(np.meshgrid(*[np.arange(x) for x in nb], indexing="ij"), -1).reshape(-1, 3)
        self._block_origin = lower + bi * (B * voxel)          # each block's lower corner
        li = np.stack(np.meshgrid(*[np.arange(B)] * 3, indexing="ij"), -1).reshape(-1, 3)
        self._local = (li + 0.5) * voxel                       # voxel centres from their block's corner
        lat = np.stack(np.meshgrid(*[np.arange(x + 1) for x in nb], indexing="ij"), -1).reshape(-1, 3)
        self._lattice = lower + lat * (B * voxel)              # the blocks' corners
        # blocks with a voxel above the floor (the others are outside whatever is seen)
        top = self._block_origin[:, 2] + (B - 0.5) * voxel
        self._useful = np.ones(nblocks, bool) if self.floor is None else top > self.floor

    def _over_corners(self, a: np.ndarray):
        """(min, max) per block of a value at the lattice of block corners."""
        bx, by, bz = self.blocks
        lo = hi = a.reshape(bx + 1, by + 1, bz + 1)
        for axis in range(3):                      # separable: along z, y, then x
            n = lo.shape[axis] - 1
            a0 = (slice(None),) * axis + (slice(0, n),)
            a1 = (slice(None),) * axis + (slice(1, n + 1),)
            lo, hi = np.minimum(lo[a0], lo[a1]), np.maximum(hi[a0], hi[a1])
        return lo.ravel(), hi.ravel()

    # --- dense views of the volume ---------------------------------------------------------
    def dense(self, a: np.ndarray) -> np.ndarray:
        """A per-voxel block array (nblocks, 64) as a dense (nx, ny, nz) grid."""
        bx, by, bz = self.blocks
        return a.reshape(bx, by, bz, B, B, B).transpose(0, 3, 1, 4, 2, 5).reshape(self.shape)

    def grids(self):
        """(weight, tsdf, hidden) as dense grids (kept until the next view; do not modify them)."""
        if self._grids is None or self._grids[0] != self.views:
            self._grids = (self.views, self.dense(self.weight), self.dense(self.tsdf), self.dense(self.hidden))
        return self._grids[1:]

    def centres(self, axis: int) -> np.ndarray:
        """The voxel centres' coordinates along one axis (world, m)."""
        return self.lower[axis] + (np.arange(self.shape[axis]) + 0.5) * self.voxel

    def above_floor(self) -> np.ndarray:
        """(nz,) bool: the voxel layers above the floor (all of them without a floor)."""
        z = self.centres(2)
        return np.ones(len(z), bool) if self.floor is None else z > self.floor

    def states(self):
        """(free, occupied, unknown) dense boolean grids; the layers at or below the floor are in none
        of them (outside)."""
        w, t, _ = self.grids()
        up = self.above_floor()[None, None, :]
        seen = (w > 0) & up
        free = seen & (t > 0)
        return free, seen & ~free, (w == 0) & up

    def hidden_unknown(self) -> np.ndarray:
        """Dense boolean grid of the unknown voxels seen behind a surface (what the object may fill),
        as opposed to those no view had in its field (no evidence of anything)."""
        w, _, hidden = self.grids()
        return hidden & (w == 0)

    def surface_and_frontier(self, near: int | None = None):
        """(surface, frontier) dense boolean grids: occupied voxels next to free ones (the seen
        surface), and unknown voxels next to free ones (the edge of the seen space, 6-neighbours)
        within `near` voxels (along each axis) of an occupied one (default NEAR_SURFACE; 0:
        anywhere): the rims of the seen surface and of its shadows, not the edges of the space no
        return came from (beyond the support, whose voxels no view can tell)."""
        free, occupied, unknown = self.states()
        near = NEAR_SURFACE if near is None else int(near)
        frontier = unknown & _dilate6(free)
        if near > 0:
            frontier &= _near(occupied, near)
        return occupied & _dilate6(free), frontier

    def coverage(self) -> float:
        """The fraction of the seen surface that is closed: observed surface voxels / (observed
        surface + frontier voxels near it); 0 before any view (thesis 5.2.3: views until the model
        is done)."""
        surface, frontier = self.surface_and_frontier()
        s, f = int(surface.sum()), int(frontier.sum())
        return s / (s + f) if s + f else 0.0

    def field(self) -> np.ndarray:
        """The dense signed distance field (in truncations, positive outside) the surface is made of:
        the average where seen, -1 (inside) where never seen (with `unseen_inside` False, only where
        seen behind a surface: a voxel no view had in its field is outside), positive at or below
        the floor (the half-space above the support plane intersected with the seen object). The layers within
        `base` of the floor are the section above them carried down to it (a voxel there is as
        outside as the one above it): the support's noisy returns leave no rim around the object.
        close_bottom: the first layer above the floor is inside over the object's footprint (that
        section with its holes filled): a cavity seen empty down to the support through a bottom
        thinner than the noise (a mug's) keeps a bottom a voxel thick."""
        w, t, hidden = self.grids()
        f = np.where(w > 0, t, np.float32(-1.0))
        if not self.unseen_inside:
            f[~hidden & (w == 0)] = 1.0
        if self.floor is not None:
            np.maximum(f, self.floor_term(self.centres(2))[None, None, :], out=f)
            z = self.centres(2) - self.floor
            low = np.flatnonzero((z > 0) & (z < self.base))
            for i in low[::-1]:
                if i + 1 < f.shape[2]:
                    np.maximum(f[:, :, i], f[:, :, i + 1], out=f[:, :, i])
            up = np.flatnonzero(z > 0)
            if self.close_bottom and len(up):
                i = up[0]                                  # the first layer above the floor
                j = min(low[-1] + 1, f.shape[2] - 1) if len(low) else i
                foot = ndimage.binary_fill_holes(f[:, :, j] < 0)   # the footprint, holes filled
                f[:, :, i] = np.where(foot, np.minimum(f[:, :, i], self.floor_term(self.centres(2)[i])), f[:, :, i])
        return f

    def floor_term(self, z) -> np.ndarray:
        """The signed distance (in truncations, clipped to [-1, 1]) of heights z to the half-space
        above the floor (positive at and below it)."""
        if self.floor is None:
            return np.full(np.shape(z), -1.0, np.float32)
        return np.clip((self.floor - np.asarray(z, float)) / self.truncation, -1.0, 1.0).astype(np.float32)

    # --- fusion --------------------------------------------------------------------------
    def integrate(self, depth, k, camera_pose, weight: float = 1.0, smooth: int = 1,
                  incidence: bool = True, void: int = VOID) -> dict:
        """Fuse one depth image (H, W metres along the optical z; NaN, infinite or 0: no return) seen
        with intrinsics `k` from `camera_pose` (4x4, the optical frame in the world: z forward, x
        right, y down) with `weight`: each voxel's projective signed distance, truncated, into its
        running weighted average (Curless-Levoy; KinectFusion's projective TSDF). The image is
        prepared first (`prepared`: smooth, incidence, void). Returns counts of the blocks settled
        at once and projected voxel by voxel."""
        depth = np.asarray(depth, np.float32)
        if depth.shape != (k.height, k.width):
            raise ValueError(f"depth image {depth.shape} for intrinsics {k.width}x{k.height}")
        depth = np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(np.nan))   # REP 118's +-inf, 0
        depth, pixel_weight = prepared(depth, k, smooth, incidence, void=void)
        pose = np.asarray(camera_pose, float)
        inv = np.linalg.inv(pose)
        R, t = inv[:3, :3], inv[:3, 3]
        mu, behind = self.truncation, self.behind
        # blocks: their corners in the camera (a lattice shared by the blocks), their footprint
        cam = self._lattice @ R.T + t
        z = cam[:, 2]
        zs = np.where(z > NEAR, z, 1.0)
        u = k.fx * cam[:, 0] / zs + k.cx
        v = k.fy * cam[:, 1] / zs + k.cy
        zmin, zmax = self._over_corners(z)
        umin, umax = self._over_corners(u)
        vmin, vmax = self._over_corners(v)
        x0 = np.floor(umin + 0.5).astype(np.int64)
        x1 = np.floor(umax + 0.5).astype(np.int64)
        y0 = np.floor(vmin + 0.5).astype(np.int64)
        y1 = np.floor(vmax + 0.5).astype(np.int64)
        inside = (x1 >= 0) & (x0 < k.width) & (y1 >= 0) & (y0 < k.height)
        front = zmin > NEAR
        straddle = (zmax > NEAR) & ~front                    # across the camera's plane: voxel by voxel
        look = front & inside
        dmin = np.full(len(zmin), np.inf)
        dmax = np.full(len(zmin), -np.inf)
        rect = _RectMinMax(depth)
        idx = np.flatnonzero(look)
        gap = np.zeros(len(zmin), bool)
        dmin[idx], dmax[idx], gap[idx] = rect.query(
            np.clip(x0[idx], 0, k.width - 1), np.clip(x1[idx], 0, k.width - 1),
            np.clip(y0[idx], 0, k.height - 1), np.clip(y1[idx], 0, k.height - 1))
        seen = look & (dmax > -np.inf)
        free = seen & (zmax <= dmin - mu)
        hidden = seen & (zmin > dmax + behind)
        hidden_all = hidden & ~gap          # behind every return, and a return at every pixel
        near = np.flatnonzero((seen & ~free & ~hidden) | straddle)
        hid = np.flatnonzero(hidden_all & self._useful)
        near = np.union1d(near, np.flatnonzero(hidden & gap & self._useful))   # voxel by voxel, for `hidden`
        self.hidden[hid] = True
        near = near[self._useful[near]]
        free = np.flatnonzero(free & ~self.settled & self._useful)
        w = np.float32(weight)
        cap = np.float32(self.weight_cap)
        if len(free):                       # s = 1 for every voxel
            pure = self.pure[free]
            p, m = free[pure], free[~pure]
            if len(p):                      # all at 1 already: only their weights grow
                blank = self.blank[p]
                b, p = p[blank], p[~blank]
                self.weight[b] = min(w, cap)    # never seen before
                self.settled[b] = w >= self.settle
                self.blank[b] = False
            if len(p):
                wf = self.weight[p]
                wf += w
                np.minimum(wf, cap, out=wf)
                self.weight[p] = wf
                self.settled[p] = (wf >= self.settle).all(1)
            if len(m):
                tf, wf = self.tsdf[m], self.weight[m]
                wf += w
                tf += (1.0 - tf) * (w / wf)
                np.minimum(wf, cap, out=wf)
                self.tsdf[m], self.weight[m] = tf, wf
                self.pure[m] = pm = (tf >= 1.0).all(1)
                self.settled[m] = pm & (wf >= self.settle).all(1)
        if len(near):
            W2 = k.width + 2
            pad = np.full((k.height + 2, W2), np.nan, np.float32)
            pad[1:-1, 1:-1] = depth
            flat = pad.ravel()
            pad = np.zeros((k.height + 2, W2), np.float32)
            pad[1:-1, 1:-1] = pixel_weight * w
            wflat = pad.ravel()
            K = np.array([[k.fx, 0, k.cx], [0, k.fy, k.cy], [0, 0, 1.0]])
            P, p0 = K @ R, K @ t
            off = (self._local @ P.T).astype(np.float32).T                         # (3, n) per block
            base = (self._block_origin[near] @ P.T + p0).astype(np.float32)      # (m, 3)
            inv_mu = np.float32(1.0 / mu)
            for c in range(0, len(near), CHUNK):
                sel = near[c:c + CHUNK]
                b = base[c:c + CHUNK]
                hz = b[:, 2:3] + off[2]
                ok = hz > NEAR
                iz = np.divide(1.0, hz, out=np.ones_like(hz), where=ok)
                uu = b[:, 0:1] + off[0]
                uu *= iz
                uu += 1.5
                np.clip(uu, 0.0, W2 - 1, out=uu)
                vv = b[:, 1:2] + off[1]
                vv *= iz
                vv += 1.5
                np.clip(vv, 0.0, k.height + 1, out=vv)
                ii = vv.astype(np.int32)
                ii *= W2
                ii += uu.astype(np.int32)
                sdf = flat[ii]
                sdf -= hz                                                         # NaN: no return
                wadd = wflat[ii]
                front = sdf >= -behind                                            # NaN: no
                self.hidden[sel] |= (sdf < -behind) & ok
                wadd *= front & ok
                sdf *= inv_mu
                np.clip(sdf, -1.0, 1.0, out=sdf)
                tn, wn = self.tsdf[sel], self.weight[sel]
                wn += wadd
                sdf -= tn
                np.nan_to_num(sdf, copy=False)
                sdf *= wadd
                sdf /= np.maximum(wn, np.float32(1e-12))
                tn += sdf
                np.minimum(wn, cap, out=wn)
                self.tsdf[sel], self.weight[sel] = tn, wn
                self.pure[sel] = pm = (tn >= 1.0).all(1)
                self.blank[sel] = ~wn.any(1)
                self.settled[sel] = pm & (wn >= self.settle).all(1)
        self.views += 1
        self.cameras.append(pose[:3, 3].copy())
        return {"free_blocks": int(len(free)), "voxel_blocks": int(len(near)),
                "hidden_blocks": int(hidden.sum())}


def prepared(depth: np.ndarray, k, smooth: int = 1, incidence: bool = True, edge: float = EDGE,
             void: int = VOID):
    """(depth, weight) images of one view made ready for fusion: dropouts filled from their
    neighbours, each return averaged with its neighbours within `smooth` pixels that lie within
    `edge` of it (an edge-keeping box filter: the sensor's noise down by the square root of their
    count, the depth jumps kept), and each return's
    weight 1 / sigma^2 of the sensor's noise relative to a frontal return at 0.5 m (sigma grows with
    the depth and with 1 / cos of the incidence, estimated from the image's normals). A pixel without
    return whose neighbours within `void` pixels have none either looked into the void (beyond the
    furniture; not a dropout nor a surface seen edge-on, which lie next to returns): its ray is free
    to VOID_DEPTH."""
    depth = np.asarray(depth, np.float32)
    H, W = depth.shape
    depth = _dropouts_filled(depth, edge)
    ok = np.isfinite(depth)
    if smooth > 0:
        pad = np.pad(depth, smooth, constant_values=np.nan)
        total = np.zeros_like(depth)
        count = np.zeros_like(depth)
        near = np.empty((H, W), bool)
        diff = np.empty_like(depth)
        for dy in range(-smooth, smooth + 1):
            for dx in range(-smooth, smooth + 1):
                n = pad[smooth + dy:smooth + dy + H, smooth + dx:smooth + dx + W]
                np.subtract(n, depth, out=diff)
                np.abs(diff, out=diff)
                np.less(diff, edge, out=near)                     # NaN on either side: no
                total += np.where(near, n, np.float32(0.0))
                count += near
        depth = np.where(ok, total / np.maximum(count, 1), np.float32(np.nan))
    d1 = np.where(ok, depth, np.float32(1.0))
    w = np.where(ok, (np.float32(0.5) / d1) ** 2, np.float32(0.0))
    if incidence:
        w *= _cos_incidence(depth, k) ** 2
    if void > 0:      # rays that met nothing, far from any return: free to the sensor's range
        empty = ndimage.minimum_filter((~ok).view(np.uint8), size=2 * void + 1, mode="constant", cval=1) > 0
        depth = np.where(empty, np.float32(VOID_DEPTH), depth)
        w = np.where(empty, np.float32(VOID_WEIGHT), w)
    return depth, w


def _dropouts_filled(depth: np.ndarray, edge: float) -> np.ndarray:
    """The image with each pixel without return whose eight neighbours but at most two have returns
    within `edge` of each other (a dropout in a surface, not an edge) given their mean."""
    H, W = depth.shape
    pad = np.pad(depth, 1, constant_values=np.nan)
    n = np.stack([pad[1 + dy:1 + dy + H, 1 + dx:1 + dx + W] for dy in (-1, 0, 1) for dx in (-1, 0, 1)
                  if dy or dx])
    count = np.isfinite(n).sum(0)
    hole = np.isnan(depth) & (count >= 6)
    if not hole.any():
        return depth
    rows, cols = np.nonzero(hole)
    m = n[:, rows, cols]
    fill = np.nanmax(m, axis=0) - np.nanmin(m, axis=0) < edge
    out = depth.copy()
    out[rows[fill], cols[fill]] = np.nanmean(m[:, fill], axis=0)
    return out


def _cos_incidence(depth: np.ndarray, k, step: int = 2) -> np.ndarray:
    """The cosine of each return's incidence (between its ray and the surface normal, from the points
    `step` pixels around it); floored at 1/4 (the noise model's cap), and 1/4 where a neighbour has
    no return (the edges of what is seen, where the returns graze the surface)."""
    H, W = depth.shape
    s = step
    a = ((np.arange(W, dtype=np.float32) - k.cx) / k.fx)[None, :]
    b = ((np.arange(H, dtype=np.float32) - k.cy) / k.fy)[:, None]
    x, y = a * depth, b * depth
    cos = np.full((H, W), 0.25, np.float32)
    # differences along u (rows trimmed by s) and along v (columns trimmed by s), on the common inside
    ux, uy, uz = (q[s:-s, 2 * s:] - q[s:-s, :-2 * s] for q in (x, y, depth))
    vx, vy, vz = (q[2 * s:, s:-s] - q[:-2 * s, s:-s] for q in (x, y, depth))
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    ra, rb = np.broadcast_to(a[:, s:-s], nx.shape), np.broadcast_to(b[s:-s], nx.shape)
    c = np.abs(nx * ra + ny * rb + nz) / np.sqrt((nx * nx + ny * ny + nz * nz) * (ra * ra + rb * rb + 1))
    cos[s:-s, s:-s] = np.where(np.isfinite(c), np.clip(c, 0.25, 1.0), np.float32(0.25))
    return cos


class _RectMinMax:
    """Min and max of the returns (NaN skipped), and whether a pixel has none, over pixel rectangles,
    in O(1) per rectangle: tiles of 4x4 pixels and 2D sparse tables of their extrema (a rectangle is
    rounded out to whole tiles)."""

    T = 4

    def __init__(self, depth: np.ndarray):
        T = self.T
        H, W = depth.shape
        ht, wt = -(-H // T), -(-W // T)
        d = np.full((ht * T, wt * T), np.nan, np.float32)
        d[:H, :W] = depth
        d = d.reshape(ht, T, wt * T)
        lo = np.fmin.reduce(np.fmin.reduce(d, axis=1).reshape(ht, wt, T), axis=2)   # NaN: no return
        hi = np.fmax.reduce(np.fmax.reduce(d, axis=1).reshape(ht, wt, T), axis=2)
        nan = np.isnan(lo)
        lo[nan], hi[nan] = np.inf, -np.inf
        self.log2 = np.floor(np.log2(np.maximum(np.arange(max(ht, wt) + 1), 1))).astype(np.int64)
        self.ky = int(np.floor(np.log2(ht))) + 1
        self.kx = int(np.floor(np.log2(wt))) + 1
        gap = np.isnan(d).any(axis=1).reshape(ht, wt, T).any(axis=2).astype(np.float32)   # a pixel without return
        self.lo = _sparse_table(lo, self.ky, self.kx, np.minimum)
        self.hi = _sparse_table(hi, self.ky, self.kx, np.maximum)
        self.gap = _sparse_table(gap, self.ky, self.kx, np.maximum)

    def query(self, x0, x1, y0, y1):
        """(min, max, any pixel without return) over the pixels [x0, x1] x [y0, y1] (inclusive, within
        the image)."""
        T = self.T
        tx0, tx1, ty0, ty1 = x0 // T, x1 // T, y0 // T, y1 // T
        kx = self.log2[tx1 - tx0 + 1]
        ky = self.log2[ty1 - ty0 + 1]
        ax = tx1 - (1 << kx) + 1
        ay = ty1 - (1 << ky) + 1
        ht, wt = self.lo.shape[2:]
        level = (ky * self.kx + kx) * ht
        corners = [(level + y) * wt + x for y in (ty0, ay) for x in (tx0, ax)]
        lo, hi, gap = self.lo.ravel(), self.hi.ravel(), self.gap.ravel()
        a, b = (np.minimum(np.minimum(lo[corners[0]], lo[corners[1]]), np.minimum(lo[corners[2]], lo[corners[3]])),
                np.maximum(np.maximum(hi[corners[0]], hi[corners[1]]), np.maximum(hi[corners[2]], hi[corners[3]])))
        g = np.maximum(np.maximum(gap[corners[0]], gap[corners[1]]), np.maximum(gap[corners[2]], gap[corners[3]]))
        return a, b, g > 0


def _sparse_table(a: np.ndarray, ky: int, kx: int, op) -> np.ndarray:
    """table[i, j, y, x] = op over a[y : y + 2**i, x : x + 2**j] (entries reaching past the edge hold
    partial extrema, never read by a query)."""
    h, w = a.shape
    t = np.empty((ky, kx, h, w), a.dtype)
    t[0, 0] = a
    for j in range(1, kx):
        s = 1 << (j - 1)
        t[0, j] = t[0, j - 1]
        t[0, j, :, :w - s] = op(t[0, j - 1, :, :w - s], t[0, j - 1, :, s:])
    for i in range(1, ky):
        s = 1 << (i - 1)
        t[i] = t[i - 1]
        t[i, :, :h - s] = op(t[i - 1, :, :h - s], t[i - 1, :, s:])
    return t


def _near(a: np.ndarray, r: int) -> np.ndarray:
    """The voxels within r (Chebyshev) of one in `a`: a separable maximum over the box that holds
    them, a margin of r."""
    out = np.zeros(a.shape, bool)
    idx = [np.flatnonzero(a.any(axis=tuple(j for j in range(3) if j != i))) for i in range(3)]
    if not len(idx[0]):
        return out
    box = tuple(slice(max(x[0] - r, 0), x[-1] + r + 1) for x in idx)
    out[box] = ndimage.maximum_filter(a[box].view(np.uint8), size=2 * r + 1, mode="constant") > 0
    return out


def _dilate6(a: np.ndarray) -> np.ndarray:
    """The voxels with a 6-neighbour in `a` (the grid's border has none beyond)."""
    out = np.zeros_like(a)
    out[1:] |= a[:-1]
    out[:-1] |= a[1:]
    out[:, 1:] |= a[:, :-1]
    out[:, :-1] |= a[:, 1:]
    out[:, :, 1:] |= a[:, :, :-1]
    out[:, :, :-1] |= a[:, :, 1:]
    return out
