"""Rigid poses as 4x4 matrices, from and to a position and a unit quaternion (x, y, z, w: the
order of geometry_msgs/Quaternion and scipy)."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def matrix(position, quaternion) -> np.ndarray:
    """The 4x4 pose; an all-zero quaternion (a default message) is the identity."""
    quat = np.asarray(quaternion, dtype=float)
    if not np.any(quat):
        quat = np.array([0.0, 0.0, 0.0, 1.0])
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(quat / np.linalg.norm(quat)).as_matrix()
    m[:3, 3] = position
    return m


def position_quaternion(m) -> tuple[np.ndarray, np.ndarray]:
    """(position (3,), quaternion (x, y, z, w)) of a 4x4 pose."""
    m = np.asarray(m, dtype=float)
    return m[:3, 3].copy(), Rotation.from_matrix(m[:3, :3]).as_quat()


def quaternion_angle(a, b) -> float:
    """The rotation angle (rad, in [0, pi]) between two orientations given as unit quaternions."""
    return float(2 * np.arccos(min(1.0, abs(float(np.dot(a, b))))))


def rotation_angle(a, b) -> float:
    """The rotation angle (rad) between the orientations of two 4x4 poses (or 3x3 rotations)."""
    ra, rb = np.asarray(a, float)[:3, :3], np.asarray(b, float)[:3, :3]
    return float(np.arccos(np.clip((np.trace(ra.T @ rb) - 1.0) / 2.0, -1.0, 1.0)))
