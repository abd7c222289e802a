"""The differential-drive base (thesis 5.1.3: Neobotix MP-L655): how it goes from pose to pose.

A differential drive cannot slide sideways; between two poses it turns to face the line joining
them (driving forward or backward, whichever turns less), drives straight, then turns to the goal
heading. Both qarm (simulation) and xarm (trajectory planning) follow these waypoints.
"""
from __future__ import annotations

import numpy as np


def wrap(angle):
    """An angle in [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


HEADING_LIMIT = 2 * np.pi   # the base_theta joint's range is +-2 pi (urdf.base)


def _turned(th: float, turn: float) -> float:
    """th + turn, or the same heading a full turn the other way when that one would leave the joint's
    range (views around a table wind the heading up)."""
    for out in (th + turn, th + turn - 2 * np.pi, th + turn + 2 * np.pi):
        if -HEADING_LIMIT <= out <= HEADING_LIMIT:
            return out
    return th + turn


def turn_drive_turn(start, goal, eps: float = 1e-6) -> list[np.ndarray]:
    """Base poses (x, y, theta) from `start` to `goal`: start, [after turn, after drive], goal.

    Headings stay continuous (no 2 pi jumps) and within the joint's +-2 pi (a turn that would leave it
    is made the other way round); the goal heading is reached exactly when it is less than a half
    turn from the last one, otherwise its equivalent nearest angle within the range."""
    x0, y0, th = (float(v) for v in start)
    gx, gy, gth = (float(v) for v in goal)
    poses = [np.array([x0, y0, th])]
    dx, dy = gx - x0, gy - y0
    if np.hypot(dx, dy) > eps:
        heading = np.arctan2(dy, dx)
        if abs(wrap(heading - th)) > np.pi / 2:
            heading += np.pi  # drive backward
        th = _turned(th, float(wrap(heading - th)))
        if abs(th - poses[-1][2]) > eps:
            poses.append(np.array([x0, y0, th]))
        poses.append(np.array([gx, gy, th]))
    final = gth if abs(gth - th) <= np.pi else _turned(th, float(wrap(gth - th)))
    if abs(final - th) > eps or len(poses) == 1:
        poses.append(np.array([gx, gy, final]))
    return poses
