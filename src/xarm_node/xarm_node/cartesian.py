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
from imap_robots.base import turn_drive_turn
from imap_robots.tool_line import tool_line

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
    """Straight tool motion from qa to qb (same base pose), or joint interpolation if it can't."""
    waypoints = tool_line(robot, qa, qb, POS_STEP, ROT_STEP, MAX_JUMP, data)
    if waypoints is None:
        return Segment(np.stack([qa, qb]), "joint")
    return Segment(waypoints, "cartesian")


def straight_path(robot, configs, joint_space: bool = False) -> list[Segment]:
    """Segments of dense waypoints through every configuration of `configs` (K, nq); with
    `joint_space`, the arm goes straight in joint space (as gP's path planner checks motions)."""
    configs = np.asarray(configs, dtype=float)
    data = robot.data()
    segs = []
    for qa, qb in zip(configs[:-1], configs[1:]):
        q = qa
        if np.abs(qb[robot.base_idx] - qa[robot.base_idx]).max() > 1e-9:
            legs, q = base_segments(robot, qa, qb)
            segs += legs
        if np.abs(qb - q).max() > 1e-12:
            segs.append(Segment(np.stack([q, qb]), "joint") if joint_space else arm_segment(robot, q, qb, data))
    return segs


def deviation(robot, q_samples, qa, qb, data=None) -> float:
    """Largest distance of the tool, over configurations q_samples, from the segment [tool(qa), tool(qb)]."""
    data = data or robot.scratch()
    a, b = robot.frame_pose(qa, "tool", data)[:3, 3], robot.frame_pose(qb, "tool", data)[:3, 3]
    ab = b - a
    worst = 0.0
    for q in q_samples:
        p = robot.frame_pose(q, "tool", data)[:3, 3]
        s = np.clip(np.dot(p - a, ab) / max(np.dot(ab, ab), 1e-18), 0.0, 1.0)
        worst = max(worst, float(np.linalg.norm(p - (a + s * ab))))
    return worst
