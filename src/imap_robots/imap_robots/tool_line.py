"""The tool in a straight line (thesis 5.2.3): configurations whose tool pose moves linearly in
position and by slerp in orientation from qa's to qb's, the base still, each solved with the PA10's
analytic IK nearest the previous solution. xarm executes segments this way; gP checks its straight
pre-grasp approaches and lifts with the same configurations.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from . import pa10_ik


def tool_line(robot, qa, qb, pos_step: float = 0.01, rot_step: float = 0.05, max_jump: float = 0.25,
              data=None):
    """(n+1, nq) configurations from qa to qb (both included; same base pose), or None when the
    line leaves the workspace or the IK would switch branch (a joint step above `max_jump`)."""
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    data = data or robot.scratch()
    ta, tb = robot.frame_pose(qa, "tool", data), robot.frame_pose(qb, "tool", data)
    rots = Rotation.from_matrix(np.stack([ta[:3, :3], tb[:3, :3]]))
    angle = (rots[0].inv() * rots[1]).magnitude()
    n = int(max(1, np.ceil(np.linalg.norm(tb[:3, 3] - ta[:3, 3]) / pos_step), np.ceil(angle / rot_step)))
    if n == 1:
        return np.stack([qa, qb])
    s = np.linspace(0.0, 1.0, n + 1)
    poses = np.repeat(np.eye(4)[None], n + 1, 0)
    poses[:, :3, :3] = Slerp([0.0, 1.0], rots)(s).as_matrix()
    poses[:, :3, 3] = (1 - s)[:, None] * ta[:3, 3] + s[:, None] * tb[:3, 3]
    waypoints = (1 - s)[:, None] * qa + s[:, None] * qb   # base fixed; fingers interpolate
    arm = robot.arm_idx
    world_to_arm = np.linalg.inv(robot.base_pose(qa[robot.base_idx]) @ robot.base_to_arm)
    # the 2 pi shifts of the joints nearest qa's
    sols = pa10_ik.solutions(world_to_arm @ poses[1:-1] @ np.linalg.inv(robot.flange_to_tool), qa[arm])
    walk = _walk(sols, qa[arm], qb[arm], max_jump)
    if walk is None:
        return None
    waypoints[1:-1, arm] = walk
    return waypoints


def _walk(sols, start, end, max_jump: float):
    """The arm through the IK solutions (k, 8, 6) of a line's intermediate poses, each the one nearest
    the previous from `start`; None when the IK would switch branch (a joint step above `max_jump`,
    the step to `end` included)."""
    prev, out = start, []
    for s in sols:
        dist = np.abs(s - prev).max(1)
        dist[np.isnan(dist)] = np.inf
        j = int(dist.argmin())
        if dist[j] > max_jump:
            return None
        prev = s[j]
        out.append(prev)
    return None if np.abs(end - prev).max() > max_jump else out


def translation_lines(robot, q, offsets, pos_step: float = 0.01, max_jump: float = 0.25, data=None) -> list:
    """For each tool offset (world, (3,)) of `offsets`: tool_line from q to offset_configuration's end
    (the tool translated, its orientation kept: the pre-grasp approach, a lift, a lowering), or None.
    The same configurations as those two, every line's IK solved in one batch (SG_op checks two lines
    per reached grasp)."""
    q = np.asarray(q, float)
    offsets = np.asarray(offsets, float).reshape(-1, 3)
    if not len(offsets):
        return []
    tool = robot.frame_pose(q, "tool", data)
    steps = [max(1, int(np.ceil(np.linalg.norm(d) / pos_step - 1e-9))) for d in offsets]
    fractions = np.concatenate([np.arange(1, n + 1) / n for n in steps])
    poses = np.repeat(tool[None], len(fractions), 0)
    poses[:, :3, 3] += fractions[:, None] * np.repeat(offsets, steps, 0)
    arm = robot.arm_idx
    world_to_arm = np.linalg.inv(robot.base_pose(q[robot.base_idx]) @ robot.base_to_arm)
    sols = pa10_ik.solutions(world_to_arm @ poses @ np.linalg.inv(robot.flange_to_tool), q[arm])
    out, first = [], 0
    for n in steps:
        line, first = sols[first:first + n], first + n
        end = np.nansum(np.abs(line[-1] - q[arm]), axis=1)       # offset_configuration's end: nearest q's arm
        end[np.isnan(line[-1]).any(1)] = np.inf
        if not np.isfinite(end.min()):
            out.append(None)
            continue
        waypoints = np.repeat(q[None], n + 1, 0)
        waypoints[-1, arm] = line[-1, end.argmin()]
        walk = [] if n == 1 else _walk(line[:-1], q[arm], waypoints[-1, arm], max_jump)   # as tool_line
        if walk:
            waypoints[1:-1, arm] = walk
        out.append(None if walk is None else waypoints)
    return out


def offset_configuration(robot, q, offset_world, seed_arm=None, data=None):
    """The configuration (same base) whose tool is `q`'s translated by `offset_world` (3,), or None."""
    tool = robot.frame_pose(q, "tool", data)
    tool[:3, 3] += np.asarray(offset_world, float)
    arm = robot.arm_ik(tool, q[robot.base_idx], q[robot.arm_idx] if seed_arm is None else seed_arm)[0]
    if np.isnan(arm).any():
        return None
    out = np.asarray(q, float).copy()
    out[robot.arm_idx] = arm
    return out
