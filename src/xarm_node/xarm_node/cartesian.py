"""From an untimed path of configurations to dense joint waypoints whose end effector moves in
straight lines between successive configurations (thesis 5.2.3, [Herrera-Aguilar 05]).

For each pair of successive configurations: the base, if it moves, first turns, drives straight
and turns (differential drive, arm still); then the tool pose is interpolated linearly in
position and by slerp in orientation, and each intermediate pose is solved with the PA10's
analytic IK, nearest the previous solution. If a segment cannot be followed that way (out of
reach, a branch switch of the IK, a joint jump), it falls back to joint interpolation and says so.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from imap_robots.base import turn_drive_turn

POS_STEP = 0.01   # m between interpolated tool poses
ROT_STEP = 0.05   # rad
MAX_JUMP = 0.25   # rad: a larger joint step between two interpolated poses is a branch switch


@dataclass
class Segment:
    waypoints: np.ndarray   # (K, nq), first and last are the segment's ends
    kind: str               # "cartesian", "joint" (fallback) or "base"


def base_segments(robot, qa, qb) -> tuple[list[Segment], np.ndarray]:
    """Turn-drive-turn legs from qa's base pose to qb's, arm and fingers as in qa."""
    b = robot.base_idx
    segs, q = [], qa.copy()
    for pose in turn_drive_turn(qa[b], qb[b])[1:]:
        nxt = q.copy()
        nxt[b] = pose
        segs.append(Segment(np.stack([q, nxt]), "base"))
        q = nxt
    return segs, q


def arm_segment(robot, qa, qb, data=None) -> Segment:
    """Straight tool motion from qa to qb (same base pose)."""
    data = data or robot.data()
    ta, tb = robot.frame_pose(qa, "tool", data), robot.frame_pose(qb, "tool", data)
    rots = Rotation.from_matrix(np.stack([ta[:3, :3], tb[:3, :3]]))
    angle = (rots[0].inv() * rots[1]).magnitude()
    n = int(max(1, np.ceil(np.linalg.norm(tb[:3, 3] - ta[:3, 3]) / POS_STEP), np.ceil(angle / ROT_STEP)))
    if n == 1:
        return Segment(np.stack([qa, qb]), "cartesian")
    s = np.linspace(0.0, 1.0, n + 1)
    poses = np.repeat(np.eye(4)[None], n + 1, 0)
    poses[:, :3, :3] = Slerp([0.0, 1.0], rots)(s).as_matrix()
    poses[:, :3, 3] = (1 - s)[:, None] * ta[:3, 3] + s[:, None] * tb[:3, 3]
    waypoints = (1 - s)[:, None] * qa + s[:, None] * qb   # base fixed; fingers interpolate
    arm = robot.arm_idx
    from imap_robots import pa10_ik

    world_to_arm = np.linalg.inv(robot.base_pose(qa[robot.base_idx]) @ robot.base_to_arm)
    flanges = world_to_arm @ poses[1:-1] @ np.linalg.inv(robot.flange_to_tool)
    sols = pa10_ik.solutions(flanges)            # (n-1, 8, 6)
    prev = qa[arm]
    for k in range(n - 1):
        dist = np.abs(sols[k] - prev).max(1)
        dist[np.isnan(dist)] = np.inf
        j = int(dist.argmin())
        if not np.isfinite(dist[j]) or dist[j] > MAX_JUMP:
            return Segment(np.stack([qa, qb]), "joint")
        prev = sols[k, j]
        waypoints[k + 1, arm] = prev
    if np.abs(qb[arm] - prev).max() > MAX_JUMP:
        return Segment(np.stack([qa, qb]), "joint")
    return Segment(waypoints, "cartesian")


def straight_path(robot, configs) -> list[Segment]:
    """Segments of dense waypoints through every configuration of `configs` (K, nq)."""
    configs = np.asarray(configs, dtype=float)
    data = robot.data()
    segs = []
    for qa, qb in zip(configs[:-1], configs[1:]):
        q = qa
        if np.abs(qb[robot.base_idx] - qa[robot.base_idx]).max() > 1e-9:
            legs, q = base_segments(robot, qa, qb)
            segs += legs
        if np.abs(qb - q).max() > 1e-12:
            segs.append(arm_segment(robot, q, qb, data))
    return segs


def deviation(robot, q_samples, qa, qb, data=None) -> float:
    """Largest distance of the tool, over configurations q_samples, from the segment [tool(qa), tool(qb)]."""
    data = data or robot.data()
    a, b = robot.frame_pose(qa, "tool", data)[:3, 3], robot.frame_pose(qb, "tool", data)[:3, 3]
    ab = b - a
    worst = 0.0
    for q in q_samples:
        p = robot.frame_pose(q, "tool", data)[:3, 3]
        s = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
        worst = max(worst, float(np.linalg.norm(p - (a + s * ab))))
    return worst
