"""Alg. 6's sampling of exchange configurations (thesis 2.4.1, Fig. 2.7), vectorised over a batch: the
mobile bases (the active chains), the object pose q_P in the intersection of the two workspaces, the
closure of each passive chain by the PA10's analytic IK (SINGLE_LOOP_RLG), and the ranking terms
(Yoshikawa's manipulability, the bases' travel time). `side`: gp_node.exchange.Side.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from imap_robots import pa10_ik
from imap_robots import params as P
from imap_robots.base import wrap
from imap_robots.human import PALM_OFFSET, REACH

from .reach import arm_frames

ARM_REACH = pa10_ik.A2 + pa10_ik.D4          # shoulder -> wrist centre, stretched
Z_RANGE = (0.45, 1.6)                        # object heights an exchange may take place at (m)
WRIST_FOLD = 1.75     # rad: |q5| range of the sampler; folded further the hand meets link 4 (1.78-2.02)


def sample_bases(side: Side, toward: np.ndarray, radius: float, rng, n: int) -> np.ndarray:
    """(n, 3) base poses in the disc of `radius` about the current one, facing `toward` (xy),
    side-on, in between, or keeping the current heading; or the current pose (Alg. 6's active
    chains)."""
    if side.human:
        return np.repeat(side.base[None], n, 0)
    r, a = radius * np.sqrt(rng.uniform(size=n)), rng.uniform(-np.pi, np.pi, n)
    xy = side.base[:2] + np.column_stack([r * np.cos(a), r * np.sin(a)])
    facing = np.arctan2(toward[1] - xy[:, 1], toward[0] - xy[:, 0])
    offsets = np.array([0.0, np.pi / 4, -np.pi / 4, np.pi / 2, -np.pi / 2, np.nan, np.inf])
    pick = offsets[rng.integers(len(offsets), size=n)]
    heading = np.where(np.isnan(pick), side.base[2], facing + np.nan_to_num(pick)) + rng.normal(0, 0.15, n)
    out = np.column_stack([xy, wrap(heading)])
    out[np.isinf(pick)] = side.base          # staying where it is
    return out


def workspace(side: Side, bases: np.ndarray):
    """(shoulders (n, 3), reach radius, grasp -> reach point offset in the object frame (3,)): the PA10's
    wrist centre within ARM_REACH of its shoulder, or the human's palm centre within REACH[1]."""
    if side.human:
        return np.repeat(side.agent.shoulder[None], len(bases), 0), REACH[1], \
            side.grasp[:3, 3] - PALM_OFFSET * side.grasp[:3, 2]
    flange = side.grasp @ np.linalg.inv(side.agent.flange_to_tool)
    shoulder_in_base = side.agent.base_to_arm[:3, 3] + (0.0, 0.0, pa10_ik.D1)
    c, s = np.cos(bases[:, 2]), np.sin(bases[:, 2])
    sx, sy, sz = shoulder_in_base
    shoulders = np.column_stack([bases[:, 0] + c * sx - s * sy, bases[:, 1] + s * sx + c * sy, np.full(len(bases), sz)])
    return shoulders, ARM_REACH, flange[:3, 3] - pa10_ik.D6 * flange[:3, 2]


def sample_object_poses(sides, bases, rng):
    """Alg. 6's SAMPLE_q_P: (n, 4, 4) object poses and the (n,) mask of those in both workspaces."""
    n = len(bases[0])
    rot = Rotation.random(n, random_state=rng).as_matrix()
    centres, radii = [], []
    for side, b in zip(sides, bases):
        shoulders, reach, offset = workspace(side, b)
        centres.append(shoulders - rot @ offset)           # the object origin's sphere of this chain
        radii.append(reach)
    centres, radii = np.stack(centres), np.array(radii)[:, None]
    lo = (centres[:, :, :2] - radii[..., None]).max(0)
    hi = (centres[:, :, :2] + radii[..., None]).min(0)
    xy = lo + rng.uniform(size=(n, 2)) * (hi - lo)
    half2 = radii ** 2 - ((xy[None] - centres[:, :, :2]) ** 2).sum(-1)
    half = np.sqrt(np.maximum(half2, 0.0))
    z_lo = np.maximum((centres[:, :, 2] - half).max(0), Z_RANGE[0])
    z_hi = np.minimum((centres[:, :, 2] + half).min(0), Z_RANGE[1])
    ok = (lo < hi).all(1) & (half2 >= 0).all(0) & (z_lo < z_hi)
    poses = np.repeat(np.eye(4)[None], n, 0)
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = np.column_stack([xy, z_lo + rng.uniform(size=n) * (z_hi - z_lo)])
    return poses, ok


def close_chain(side: Side, bases: np.ndarray, tools: np.ndarray):
    """SINGLE_LOOP_RLG: (n, nq) whole configurations (NaN arms) and the (n,) mask of closed ones.
    Of the PA10's (up to 8) solutions, the nearest the folded arm whose wrist is not folded back
    (|q5| <= WRIST_FOLD: a self-collision the sampler avoids before any coal query)."""
    if side.human:
        return None, side.agent.reachable(tools)
    robot = side.agent
    seed = robot.neutral()[robot.arm_idx]
    sols = pa10_ik.solutions(arm_frames(robot, bases) @ tools @ np.linalg.inv(robot.flange_to_tool), seed)
    dist = np.abs(sols - seed).sum(2) + np.where(np.abs(sols[:, :, 4]) > WRIST_FOLD, np.inf, 0.0)
    best = np.nan_to_num(dist, nan=np.inf).argmin(1)                     # none: a NaN or folded row
    arms = sols[np.arange(len(sols)), best]
    q = np.repeat(robot.neutral()[None], len(bases), 0)
    q[:, robot.base_idx], q[:, robot.arm_idx], q[:, robot.finger_idx] = bases, arms, side.fingers
    return q, ~np.isnan(arms).any(1) & robot.within_limits(np.nan_to_num(q)) & (np.abs(arms[:, 4]) <= WRIST_FOLD)


def manipulability(arms: np.ndarray) -> np.ndarray:
    """(n,) Yoshikawa's measure sqrt(det J J^T) = |det J| of the PA10's 6x6 geometric Jacobian
    (the same for every point of the hand: changing the point is a unimodular map of J)."""
    frames = [np.repeat(np.eye(4)[None], len(arms), 0)]
    for i in range(6):
        frames.append(frames[-1] @ pa10_ik.dh_transforms(arms, rows=[i]))
    tip = frames[-1][:, :3, 3]
    z = np.stack([f[:, :3, 2] for f in frames[:6]], -1)                 # (n, 3, 6)
    p = np.stack([f[:, :3, 3] for f in frames[:6]], -1)
    jac = np.concatenate([np.cross(z, tip[:, :, None] - p, axis=1), z], 1)
    return np.abs(np.linalg.det(jac))


def travel_time(start: np.ndarray, goals: np.ndarray) -> np.ndarray:
    """(n,) s for the differential base to go from `start` to each goal (base.turn_drive_turn)."""
    d = goals[:, :2] - start[:2]
    dist = np.hypot(d[:, 0], d[:, 1])
    heading = np.arctan2(d[:, 1], d[:, 0])
    heading = np.where(np.abs(wrap(heading - start[2])) > np.pi / 2, heading + np.pi, heading)
    turns = np.where(dist > 1e-6, np.abs(wrap(heading - start[2])) + np.abs(wrap(goals[:, 2] - heading)),
                     np.abs(wrap(goals[:, 2] - start[2])))
    return dist / P.BASE_SPEED[0] + turns / P.BASE_SPEED[1]
