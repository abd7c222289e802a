"""Contact points of the Barrett hand (thesis 3.3.1, Alg. 10, eq. 3.9-3.11).

The hand frame H_F is placed on the grasp frame. Each finger is a planar two-link chain whose
outer joint follows the inner one (theta_2 = offset + tau theta_1), so its fingertip sweeps a
curve as theta_1 goes from 0 to its limit. The contact is where that curve first meets the object
surface: the curve is sampled (in the hand frame, once per spread value, by the robot's own
forward kinematics), each chord is cast as a ray on the mesh, and theta_1 at the hit is the
solution of eq. 3.11 on that chord (linear in mu along P = P_1 + mu (P_2 - P_1), eq. 3.10).
Besides the fingertip, points along the proximal and distal links sweep their own curves (on the
links' inner faces), so that an object smaller than the finger is met by the link that reaches
it first (the thesis' fingertip-only model would let the fingertip pass over it).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from imap_robots import params as P

from .gripper3 import GAP, Contacts

SAMPLES = 15  # curve samples over the inner joint range (10 degrees apart)
LINK_POINTS = ((0.25, 0.0), (0.5, 0.0), (0.75, 0.0), (1.0, 0.0), (1.0, 0.33), (1.0, 0.67), (1.0, 1.0))
# (fraction along the proximal link, fraction along the distal link) of the sampled points
ACROSS = (0.0, -1.0, 1.0)  # and across the links' inner faces (x half the link width, along the joint axis)


@lru_cache(maxsize=None)
def fingertip_curves(robot, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """(3 fingers, len(ACROSS) x len(LINK_POINTS), SAMPLES, 3) positions in the hand (tool) frame
    of points on each finger's links (the fingertip among them), and the inner angles.

    The points cover the links' inner faces across their width too: a finger off the object's
    centre plane (F1, F2 are 25 mm aside) meets a round object with the inner edge of its links,
    not their centre line (sampling that line only put the links up to 10 mm into a 30 mm sphere)."""
    thetas = np.linspace(P.BH_INNER_RANGE[0], P.BH_INNER_RANGE[1], SAMPLES)
    data = robot.data()
    curves = np.zeros((3, len(ACROSS), len(LINK_POINTS), SAMPLES, 3))
    for k, th in enumerate(thetas):
        q = robot.neutral()
        q[robot.finger_idx] = robot.barrett_joints(spread, [th, th, th])
        inv = np.linalg.inv(robot.frame_pose(q, "tool", data))
        for f in range(3):
            inner = (inv @ robot.frame_pose(q, f"bh_f{f + 1}_proximal", data))[:3, 3]
            outer = (inv @ robot.frame_pose(q, f"bh_f{f + 1}_distal", data))[:3, 3]
            tip = (inv @ robot.frame_pose(q, f"bh_f{f + 1}_tip", data))[:3, 3]
            axis = (inv @ robot.frame_pose(q, f"bh_f{f + 1}_proximal", data))[:3, 0]   # the joint axis
            for i, side in enumerate(ACROSS):
                for j, (a, b) in enumerate(LINK_POINTS):
                    curves[f, i, j, k] = inner + a * (outer - inner) + b * (tip - outer) \
                        + side * P.BH_LINK_WIDTH / 2 * axis
    curves = curves.reshape(3, -1, SAMPLES, 3)
    # the links' inner faces lead by half a link width in the direction they sweep
    sweep = np.gradient(curves, axis=2)
    sweep /= np.maximum(np.linalg.norm(sweep, axis=-1, keepdims=True), 1e-12)
    return curves + P.BH_LINK_WIDTH / 2 * sweep, thetas


STANDOFFS = (0.01, 0.03, 0.05, 0.07, 0.09)  # m from the hand's front (the knuckles) to the object along the approach
FRONT = P.BH_TOOL_Z - P.BH_PALM_HEIGHT - P.BH_LINK_WIDTH   # m: the knuckles' front face, behind the hand frame
APERTURE = 0.05                              # m: the finger bases' half distance across the closing (Y) direction


def standoff_frames(frames: np.ndarray, obj) -> np.ndarray:
    """The grasp frames, and copies moved back along their approach axis so that the hand stands
    off the object: the hand frame is FRONT ahead of the knuckles (a link width out of the palm: a
    gap measured from the palm face left them up to 12 mm in the object), which for an object
    larger than that would put them inside it. The extent is measured behind each frame's own
    origin (Alg. 8 displaces and perturbs the frames along their approach axis too)."""
    z = frames[:, :3, 2]
    reach_back = np.einsum("ni,ni->n", frames[:, :3, 3], z) - (obj.mesh.vertices @ z.T).min(0)
    out = [frames]
    for gap in STANDOFFS:
        shift = np.maximum(reach_back + gap - FRONT, 0.0)
        moved = frames.copy()
        moved[:, :3, 3] -= shift[:, None] * z
        out.append(moved[shift > 0])
    return np.concatenate(out)


def centred_frames(frames: np.ndarray, vertices: np.ndarray, reach: float = 0.08, tol: float = 0.001) -> np.ndarray:
    """The frames, and copies moved along their closing axis Y onto the middle of the object's
    extent between the fingers (its vertices from the knuckles' front to `reach` ahead of the frame).
    F3 and F1/F2 stand at -+APERTURE: the open links leave an object as wide as the soup can (68 mm)
    5 mm a side, so Alg. 8's displacements and perturbations across Y put it in the open fingers,
    and the hand closes from open (thesis 3.3.1, Alg. 10). Copies only where they move >= tol and
    the extent fits between the open links."""
    org = np.einsum("ni,ni->n", frames[:, :3, 3], frames[:, :3, 2])
    z = vertices @ frames[:, :3, 2].T - org                                   # (V, N)
    y = vertices @ frames[:, :3, 1].T - np.einsum("ni,ni->n", frames[:, :3, 3], frames[:, :3, 1])
    band = (z > -FRONT) & (z < reach)
    lo, hi = np.where(band, y, np.inf).min(0), np.where(band, y, -np.inf).max(0)
    with np.errstate(invalid="ignore"):      # no vertex in the band: inf - inf
        mid = (lo + hi) / 2
    keep = np.isfinite(mid) & (np.abs(mid) >= tol) & (hi - lo < 2 * APERTURE - P.BH_LINK_WIDTH)
    moved = frames[keep].copy()
    moved[:, :3, 3] += mid[keep, None] * moved[:, :3, 1]
    return np.concatenate([frames, moved])


def mass_centred(frames: np.ndarray, center) -> np.ndarray:
    """The frames moved along their X onto the mass centre: F1 and F2 stand at +-X
    (BH_SPREAD_BASES), so their pair straddles the mass centre and the weight's moment about the
    closing axis is shared by both (a pair to one side leaves it to the nearer finger's friction).
    Alg. 8's displacements along a frame's X so become more draws around the mass centre."""
    x = np.einsum("nij,ni->nj", frames[:, :3, :3], center - frames[:, :3, 3])[:, 0]
    out = frames.copy()
    out[:, :3, 3] += x[:, None] * frames[:, :3, 0]
    return out


@lru_cache(maxsize=None)
def open_diagonals(robot, spread: float) -> np.ndarray:
    """(M, 2, 3): the two diagonals of each link's square section at the LINK_POINTS, the fingers
    open (inner angle 0: where their closing starts), in the hand (tool) frame. The fingertip's
    section is taken at the end face of the distal box, the centre of the tip's sphere (the
    collision model's rounded tip): a square section at the tip's end reached 15 mm out of it."""
    q = robot.neutral()
    q[robot.finger_idx] = robot.barrett_joints(spread, np.zeros(3))
    data = robot.data()
    inv = np.linalg.inv(robot.frame_pose(q, "tool", data))
    half = P.BH_LINK_WIDTH / 2
    out = []
    for f in range(1, 4):
        prox, dist = (inv @ robot.frame_pose(q, f"bh_f{f}_{link}", data) for link in ("proximal", "distal"))
        tip = (inv @ robot.frame_pose(q, f"bh_f{f}_tip", data))[:3, 3]
        for a, b in LINK_POINTS:
            b = min(b, 1.0 - half / P.BH_DISTAL)
            link = dist if b else prox                      # the link the point is on: its Z along it
            centre = prox[:3, 3] + a * (dist[:3, 3] - prox[:3, 3]) + b * (tip - dist[:3, 3])
            axis, across = link[:3, 0], link[:3, 1]         # the joint axis, the sweep direction
            for side in (1.0, -1.0):
                d = half * (axis + side * across)
                out.append((centre - d, centre + d))
    return np.array(out)


def open_overlaps(caster, frames: np.ndarray, robot, spread: float) -> np.ndarray:
    """(N,) the open fingers already cross the object's surface at these frames: a diagonal of a
    link's section meets it (a surface through a square section separates a corner from its centre).
    Such a hand can neither start closing there (Alg. 10 closes from open) nor open to let go."""
    seg = open_diagonals(robot, float(spread))
    ends = seg.reshape(-1, 3) @ frames[:, :3, :3].transpose(0, 2, 1) + frames[:, None, :3, 3]   # (N, 2M, 3)
    a, b = ends[:, 0::2], ends[:, 1::2]
    length = np.linalg.norm(b - a, axis=-1)
    hit, _, _, dist = caster.first(a.reshape(-1, 3), ((b - a) / length[..., None]).reshape(-1, 3))
    return (hit & (dist <= length.reshape(-1))).reshape(len(frames), -1).any(1)


def contacts(caster, frames: np.ndarray, robot, spread: float = 0.0) -> Contacts:
    """Alg. 10 at every frame whose open fingers are clear of the object (open_overlaps: the others
    are not swept)."""
    n = len(frames)
    clear = ~open_overlaps(caster, frames, robot, spread) if n else np.zeros(0, bool)
    if clear.all():
        return _swept(caster, frames, robot, spread)
    out = Contacts(frames.copy(), np.full((n, 3, 3), np.nan), np.zeros((n, 3, 3)), np.full((n, 3), -1),
                   np.concatenate([np.full((n, 1), spread), np.zeros((n, 3))], 1), np.zeros(n, bool))
    if clear.any():
        c = _swept(caster, frames[clear], robot, spread)
        for name in ("points", "normals", "faces", "fingers", "valid"):
            getattr(out, name)[clear] = getattr(c, name)
    return out


def _centre_line(first, length, point):
    """The touching link point, moved to the link's centre line (ACROSS[0]) where that touches
    too, within GAP: a link lying flat on a face touches it across its width, and the patch's
    centre is the contact, not the edge that a tie (or a hair's tilt) makes first. `first` (n, 3,
    P) the chord index + mu of each point's first touch, `length` the chords' lengths."""
    n_links = len(LINK_POINTS)
    along = point % n_links                                  # ACROSS-major: index = side * n_links + along
    t0 = np.take_along_axis(first, point[..., None], 2)[..., 0]
    tc = np.take_along_axis(first, along[..., None], 2)[..., 0]
    chord = np.where(np.isfinite(tc), np.floor(np.minimum(tc, length.shape[-1] - 1)), 0).astype(int)
    step = np.take_along_axis(np.take_along_axis(length, along[..., None, None], 2)[..., 0, :],
                              chord[..., None], 2)[..., 0]
    with np.errstate(invalid="ignore"):
        flat = np.isfinite(tc) & ((tc - t0) * step <= GAP)
    return np.where(flat, along, point)


def _swept(caster, frames: np.ndarray, robot, spread: float) -> Contacts:
    curves, thetas = fingertip_curves(robot, float(spread))
    n = len(frames)
    rot, org = frames[:, :3, :3], frames[:, :3, 3]
    world = (curves.reshape(-1, 3) @ rot.transpose(0, 2, 1)).reshape(n, *curves.shape) \
        + org[:, None, None, None, :]                     # (n,3,P,S,3); a matmul: the einsum was 100x slower
    start, chord = world[..., :-1, :], np.diff(world, axis=-2)
    length = np.linalg.norm(chord, axis=-1)
    hit, pts, faces, dist = caster.first(start.reshape(-1, 3), (chord / length[..., None]).reshape(-1, 3))
    shape = start.shape[:4]                                                   # (n, 3, P, S-1)
    hit = (hit & (dist <= length.reshape(-1)) & (dist >= 0)).reshape(shape)
    pts, faces = pts.reshape(*shape, 3), faces.reshape(shape)
    # a chord meeting a facet from behind started inside the object: the link was already in it
    entering = (caster.normals[np.maximum(faces, 0)] * chord).sum(-1) < 0
    mu = np.where(hit, dist.reshape(shape) / length, np.inf)
    when = np.where(hit, np.arange(shape[3]) + mu, np.inf)                    # chord index + mu
    first_point = np.where(entering, when, np.inf).min(3)                     # (n, 3, P)
    inside = (np.where(entering, np.inf, when).min(3) < first_point).any((1, 2))
    point = _centre_line(first_point, length, first_point.argmin(2))          # the link point that touches first
    t = np.take_along_axis(first_point, point[..., None], 2)[..., 0]          # (n, 3)
    valid = np.isfinite(t).all(1) & (t > 1e-3).all(1) & ~inside  # t = 0: touching at the open position
    chord_k = np.where(np.isfinite(t), np.floor(t), 0).astype(int)
    theta = thetas[0] + np.where(np.isfinite(t), t, 0.0) * (thetas[1] - thetas[0])
    sel = lambda a: a[np.arange(n)[:, None], np.arange(3)[None], point, chord_k]  # noqa: E731
    points, face = sel(pts), sel(faces)
    normals = np.zeros((n, 3, 3))
    normals[valid] = -caster.normals[face[valid]]
    fingers = np.concatenate([np.full((n, 1), spread), theta], 1)             # spread, 3 inner
    return Contacts(frames.copy(), points, normals, np.where(valid[:, None], face, -1), fingers, valid)
