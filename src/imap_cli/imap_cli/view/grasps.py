"""Grasps in rerun: the grasp frames (axes), the contact points, their normals (arrows into the
object) and friction cones (apex at the contact, opening out of the object, half-angle atan mu),
coloured by quality: the best of the grasps shown together green, the worst red."""
from __future__ import annotations

import numpy as np
import rerun as rr

from imap_core.friction import cone_edges
from genom import convert

AXIS = 0.05          # m: length of a grasp frame's axes
NORMAL = 0.03        # m: length of a contact normal's arrow
CONE = 0.02          # m: height of a friction cone
EDGES = 8            # edges of a drawn cone
BEST, WORST = np.array([40, 200, 60]), np.array([220, 40, 40])
XYZ = np.array([[230, 40, 40], [40, 200, 40], [40, 90, 230]], dtype=np.uint8)


def colours(quality) -> np.ndarray:
    """(N, 3) uint8: WORST at the lowest quality to BEST at the highest (all BEST if equal)."""
    q = np.asarray(quality, float)
    span = np.ptp(q) if q.size else 0.0
    t = (q - q.min()) / span if span > 0 else np.ones_like(q)
    return (np.outer(1 - t, WORST) + np.outer(t, BEST)).astype(np.uint8)


def cone_mesh(points, normals, mu: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (K (EDGES + 1), 3) and triangles of K open cones: apex, then the rim."""
    rim = points[:, None] + CONE * cone_edges(-normals, mu, EDGES)            # (K, EDGES, 3)
    vertices = np.concatenate([points[:, None], rim], axis=1).reshape(-1, 3)
    apex = (EDGES + 1) * np.arange(len(points))[:, None]
    i = np.arange(EDGES)
    triangles = np.stack(np.broadcast_arrays(apex, apex + 1 + i, apex + 1 + (i + 1) % EDGES), -1)
    return vertices, triangles.reshape(-1, 3)


def of_reply(reply) -> list:
    """The grasps a reply carries: plan_grasp's best, plan_grasp_set's set, plan_double_grasp's two;
    none if it failed (or carries none)."""
    if not getattr(reply, "success", False):
        return []
    if hasattr(reply, "grasps"):
        return list(reply.grasps)
    if hasattr(reply, "first"):
        return [reply.first, reply.second]
    return [reply.grasp] if hasattr(reply, "grasp") else []


def log(rec: rr.RecordingStream, root: str, grasps, mu: float, colour=None) -> None:
    """Grasps (imap_interfaces/Grasp) under `root`, replacing what was there; none: cleared.
    `colour`: one colour for all (a diff's two sides) instead of their qualities'."""
    if not grasps:
        rec.log(root, rr.Clear(recursive=True))
        return
    frames = np.array([convert.pose_matrix(g.grasp_frame) for g in grasps])
    points = np.array([[p.x, p.y, p.z] for g in grasps for p in g.contacts]).reshape(-1, 3)
    normals = np.array([[n.x, n.y, n.z] for g in grasps for n in g.normals]).reshape(-1, 3)
    owner = np.repeat(np.arange(len(grasps)), [len(g.contacts) for g in grasps])
    colour = colours([g.quality for g in grasps])[owner] if colour is None else np.tile(colour, (len(owner), 1))
    rec.log(f"{root}/frames", rr.Arrows3D(
        origins=np.repeat(frames[:, :3, 3], 3, axis=0),
        vectors=AXIS * frames[:, :3, :3].transpose(0, 2, 1).reshape(-1, 3),
        colors=np.tile(XYZ, (len(grasps), 1))))
    rec.log(f"{root}/contacts", rr.Points3D(points, colors=colour, radii=0.004))
    rec.log(f"{root}/normals", rr.Arrows3D(origins=points - NORMAL * normals, vectors=NORMAL * normals,
                                           colors=colour))
    vertices, triangles = cone_mesh(points, normals, mu)
    rec.log(f"{root}/cones", rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles,
                                       vertex_colors=np.repeat(colour, EDGES + 1, axis=0)))
