"""Grasps of the human hand (thesis 3.7.1, Fig. 3.15, eq. 3.19): the Barrett hand's approach with the
thumb, index and middle fingers of imap_robots.human_hand.

For each tendon ratio tau (TAUS: "we can generate a set of finger trajectories by setting tau with
different values, contrary to the Barrett hand") the trajectories of points on each finger's three
links are sampled in the hand frame, and where they first meet the object is found by
curve_contacts (the point between P_1 and P_2, the intersections of the finger's extreme
trajectories with the surface, solving eq. 3.19's one unknown theta_2). The contacts are hard
fingers with Coulomb friction, as the robots' (3.5.1); force closure, quality and ranking are the
planner's (Alg. 7): the hand alone, as IGP_op plans the receiver's grasp (4.6).
"""
from __future__ import annotations

import time
from functools import lru_cache

import numpy as np

from imap_robots import collision
from imap_robots import human_hand as H

from .curve_contacts import first_touch
from .force_closure import li_force_closure
from .frames import grasp_frames
from .gripper3 import Contacts
from .obstacles import placed
from .planner import Counts, _grasps

SAMPLES = 16                                  # samples of theta_2 along each trajectory
ALONG = (0.5, 1.0)                            # points on each link (fraction from its proximal joint)
STANDOFFS = (0.01, 0.03)                      # m between the object and the palm, moved back
PALM_REACH = float(np.hypot(H.PALM[0], H.PALM[1]) / 2)   # m: the palm's footprint about the approach axis
OPEN_MARGIN = np.radians(3)                   # flexion opened for the hand-object check


@lru_cache(maxsize=None)
def trajectories(tau: float) -> tuple[np.ndarray, np.ndarray]:
    """(3 fingers, 3 x len(ALONG) link points, SAMPLES, 3) positions in the hand frame of points on
    the links' pads (the capsule's surface leading in the closing motion), and the theta_2 samples."""
    theta2 = H.flexions(tau, SAMPLES)
    chain = H.joints(np.repeat(theta2[:, None], 3, 1), tau)            # (S, 3, 4, 3)
    a, b = chain[:, :, :-1], chain[:, :, 1:]                             # the links' ends (S, 3, 3, 3)
    pts = np.stack([a + f * (b - a) for f in ALONG], 3)                  # (S, 3, 3 links, len(ALONG), 3)
    curves = pts.reshape(SAMPLES, 3, -1, 3).transpose(1, 2, 0, 3)
    sweep = np.gradient(curves, axis=2)
    sweep /= np.maximum(np.linalg.norm(sweep, axis=-1, keepdims=True), 1e-12)
    return curves + H.FINGER_RADIUS * sweep, theta2


def standoff_frames(frames: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """The grasp frames, and copies moved back along their approach axis until the palm's front face
    stands STANDOFFS off the object's (hull's) vertices within the palm's footprint (else it is in it)."""
    z, origin = frames[:, :3, 2], frames[:, :3, 3]
    rel = vertices[None] - origin[:, None]                               # (N, V, 3)
    along = np.einsum("nvj,nj->nv", rel, z)
    lateral = np.linalg.norm(rel - along[..., None] * z[:, None], axis=-1)
    behind = np.where(lateral <= PALM_REACH, -along, -np.inf).max(1)    # the object's extent behind the origin
    out = [frames]
    for gap in STANDOFFS:
        shift = np.maximum(behind + gap - H.AHEAD, 0.0)
        moved = frames.copy()
        moved[:, :3, 3] -= shift[:, None] * z
        out.append(moved[shift > 0])
    return np.concatenate(out)


def contacts(caster, frames: np.ndarray, tau: float) -> Contacts:
    """The thumb's, index's and middle finger's contacts for hand frames (N, 4, 4) in the object
    frame and one tendon ratio; the fingers' values (tau, theta_2 of each) at the contacts."""
    curves, theta2 = trajectories(float(tau))
    touch = first_touch(caster, frames, curves, theta2)
    n = len(frames)
    normals = np.zeros((n, 3, 3))
    normals[touch.valid] = -caster.normals[touch.faces[touch.valid]]
    fingers = np.column_stack([np.full(n, tau), np.nan_to_num(touch.joint)])
    return Contacts(frames.copy(), touch.points, normals, touch.faces, fingers, touch.valid)


def _free(hand, frame, values, obstacles) -> bool:
    """coal: the hand against the object (fingers opened OPEN_MARGIN: they touch it by construction)
    and the obstacles, at a world grasp frame; obstacles[0] is the object."""
    for shapes, others in ((hand.placed(frame, hand.joints(values, OPEN_MARGIN)), obstacles[:1]),
                           (hand.placed(frame, values), obstacles[1:])):
        if others and any(collision.collides_any(g, tf, others) for g, tf in shapes):
            return False
    return True


def plan(hand, obj, object_pose, obstacles=(), *, seed: int = 0, collect: int = 10, friction: float = 0.5,
         m: int = 8, part=None, **_) -> tuple[list, Counts]:
    """The human hand's grasps of `obj` (planner.ObjectModel) at `object_pose`, best first, as
    planner.plan's free-hand search: frames from `part` (or the object), contacts per tau, force
    closure, the palm out of the object, the hand collision-free; the first `collect` ranked."""
    t0 = time.perf_counter()
    counts, rng = Counts(), np.random.default_rng(seed)
    pose = np.asarray(object_pose, float)
    source = obj if part is None else part
    frames = standoff_frames(grasp_frames(source.inertia, source.extents, displacements=1, tilts=0, spins=2,
                                          rng=rng), obj.mesh.convex_hull.vertices)
    palm = frames[:, :3, 3] - H.PALM_OFFSET * frames[:, :3, 2]
    frames = frames[~obj.caster.mesh.contains(palm)]
    others = [(obj.bvh, collision.transform(pose))] + [(g.bvh, collision.transform(p)) for _, g, p in placed(obstacles)]
    found = []
    for tau in H.TAUS:
        if len(found) >= collect:
            break
        c = contacts(obj.caster, frames, tau)
        counts.generated += len(c.valid)
        c = c.take(c.valid)
        counts.within_stroke += len(c.valid)
        c = c.take(li_force_closure(c.points, c.normals, friction))
        counts.force_closure += len(c.valid)
        for k in range(len(c.valid)):
            if len(found) >= collect:
                break
            if _free(hand, pose @ c.frames[k], c.fingers[k], others):
                found.append((c.take([k]), None))
    counts.collision_free = counts.reachable = len(found)
    grasps, robust = _grasps(obj, pose, found, friction, m, rng)
    grasps.sort(key=lambda g: -g.quality_robust)
    counts.seconds = {"robust": robust, "total": time.perf_counter() - t0}
    return grasps, counts
