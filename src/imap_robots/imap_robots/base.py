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


def turn_drive_turn(start, goal, eps: float = 1e-6) -> list[np.ndarray]:
    """Base poses (x, y, theta) from `start` to `goal`: start, [after turn, after drive], goal.

    Headings stay continuous (no 2 pi jumps); the goal heading is reached exactly when it is less
    than a half turn from the last one, otherwise its equivalent nearest angle."""
    x0, y0, th = (float(v) for v in start)
    gx, gy, gth = (float(v) for v in goal)
    poses = [np.array([x0, y0, th])]
    dx, dy = gx - x0, gy - y0
    if np.hypot(dx, dy) > eps:
        heading = np.arctan2(dy, dx)
        if abs(wrap(heading - th)) > np.pi / 2:
            heading += np.pi  # drive backward
        th = th + float(wrap(heading - th))
        if abs(th - poses[-1][2]) > eps:
            poses.append(np.array([x0, y0, th]))
        poses.append(np.array([gx, gy, th]))
    final = gth if abs(gth - th) <= np.pi else th + float(wrap(gth - th))
    if abs(final - th) > eps or len(poses) == 1:
        poses.append(np.array([gx, gy, final]))
    return poses
