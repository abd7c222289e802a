"""The straight segments at the ends of gP's paths (thesis 2.1.6, 2.3: "approach", "lift",
"depart"), around the middle that path_planning plans: a depart back along the tool's Z or a
lift, a finger pre-shape, a straight approach along the tool's Z, a lowering. One approach code
path serves PP_op's `approach` and GP_op's `plan_approach`.
"""
from __future__ import annotations

import numpy as np

from imap_robots import params as P
from imap_robots.tool_line import translation_lines

from .path_planning import PathError, plan_with_ends

APPROACH = 0.08   # m: straight pre-grasp approach along the tool's Z (plan_approach)
DEPART = 0.08     # m: the retreat back along the tool's Z after letting go (the supervisor's RETREAT)
LIFT = 0.05       # m: transfer paths lift the object this much first, lower it last
PRESHAPE = (0.01, np.radians(12))   # fingers opened from the grasp for the approach (m, rad)
TRIES = 5         # ranked grasps tried for an approach path


def preshape(robot, fingers):
    """The fingers opened a little from their grasp values, for the last straight approach."""
    if robot.end_effector == "gripper3":
        return np.clip(fingers + PRESHAPE[0], *P.GRIPPER3_STROKE)
    inner = np.clip(fingers[[2, 4, 6]] - PRESHAPE[1], *P.BH_INNER_RANGE)
    return robot.barrett_joints(fingers[0], inner)


def line_from(robot, q, offset):
    """Configurations from q (first) moving the tool by `offset` (world) in a straight line, or None."""
    return translation_lines(robot, q, [offset])[0]


def approach_ends(robot, start, goal, distance):
    """Pre-grasp (tool `distance` back along its Z, start fingers), fingers pre-shaped there, then
    the tool in a straight line (configurations 1 cm apart) to the goal."""
    line = line_from(robot, goal, -distance * robot.frame_pose(goal, "tool")[:3, 2])
    if line is None:
        return [None]
    line = line[::-1][:-1]             # pre-grasp ... up to the goal (excluded)
    pre_open = line[0].copy()
    pre_open[robot.finger_idx] = start[robot.finger_idx]
    return [pre_open, *line]


def ends(robot, start, goal, depart: float = 0.0, approach: float = 0.0, lift: float = 0.0,
         preshaped: bool = True):
    """(goal, start_ends, goal_ends) of a path: `depart` m back along the tool's Z or `lift` m up
    at the start; `approach` m along the tool's Z to the goal (fingers pre-shaped from the goal's
    when `preshaped`, else the start's; after a `lift` m lowering to the approach's start) or `lift` m
    down to it. A None end: out of reach."""
    f = robot.finger_idx
    goal = np.array(goal, dtype=float)
    up = np.array([0.0, 0.0, lift])
    start_ends, goal_ends = [], []
    if depart or lift:
        line = line_from(robot, start, -depart * robot.frame_pose(start, "tool")[:3, 2] if depart else up)
        start_ends = [None] if line is None else list(line[1:])
    if approach:
        goal[f] = preshape(robot, goal[f]) if preshaped else start[f]
        goal_ends = approach_ends(robot, start, goal, approach)
        if lift and goal_ends[0] is not None:   # a held object: lowered to the approach's start, then in
            down = line_from(robot, goal_ends[0], up)
            goal_ends = [None] if down is None else [*down[::-1][:-1], *goal_ends]
    else:
        if lift:
            line = line_from(robot, goal, up)
            goal_ends = [None] if line is None else list(line[::-1][:-1])
        goal[f] = start[f]
    return goal, start_ends, goal_ends


def approach_path(planner_for, robot, start, grasps, time_budget: float = 2.0):
    """(grasp, PathResult): the first of the ranked grasps (TRIES at most) with a collision-free
    path from `start` ending with the straight approach; `planner_for(goal)` gives the planner."""
    errors = []
    for g in grasps[:TRIES]:
        goal, start_ends, goal_ends = ends(robot, start, g.configuration, approach=APPROACH)
        try:
            return g, plan_with_ends(planner_for(goal), start, goal, start_ends, goal_ends, time_budget=time_budget)
        except PathError as e:
            errors.append(e.name)
    raise PathError("gp::no_path", f"no approach path to the {min(TRIES, len(grasps))} best grasps: {errors}")
