"""A view's robot configuration: the whole robot (base and arm) holding the wrist camera at a view
pose of the NBV semi-sphere (thesis 5.2.3), collision-free in the known world.

The camera frame is fixed on the flange (imap_robots.urdf.camera), so a camera pose is a tool pose;
gP's whole-robot reachability (gp_node.reach: base placements in the reachable zone, the PA10's
analytic IK batched over them, the collision check) finds the configuration, the current base
first (no base motion). A view's roll about the optical axis is free: a few are tried.
"""
from __future__ import annotations

import numpy as np

from gp_node import reach as R
from imap_robots.scene import Scene

ROLLS = np.radians([0.0, 90.0, -90.0, 180.0])
BASE_PLACEMENTS = 24


def tool_in_camera(robot) -> np.ndarray:
    """The tool frame in the camera's optical frame (fixed)."""
    q = robot.neutral()
    return np.linalg.inv(robot.frame_pose(q, "camera")) @ robot.frame_pose(q, "tool")


def rolled(camera_pose: np.ndarray, roll: float) -> np.ndarray:
    """The same view turned by `roll` about its optical axis."""
    c, s = np.cos(roll), np.sin(roll)
    turn = np.eye(4)
    turn[:2, :2] = [[c, -s], [s, c]]
    return camera_pose @ turn


def view_configuration(robot, scene: Scene, camera_pose: np.ndarray, start: np.ndarray, target: np.ndarray,
                       rng: np.random.Generator):
    """(configuration, the camera pose it holds) for a view, or None: the rolls of `camera_pose` in
    turn, each from the start's base first, then from base placements around `target` (world, (3,))."""
    bases = R.base_placements(np.asarray(target, float), rng, BASE_PLACEMENTS, start=start[robot.base_idx])
    bases = R.clear_bases(robot, scene, bases)
    if not len(bases):
        return None
    to_arm = R.arm_frames(robot, bases)
    tool = tool_in_camera(robot)
    for roll in ROLLS:
        view = rolled(camera_pose, roll)
        q = R.reach_with_fingers(robot, scene, view @ tool, start[robot.finger_idx], bases,
                                 seed_arm=start[robot.arm_idx], to_arm=to_arm)
        if q is not None:
            return q, view
    return None

