"""Rigid poses as 4x4 matrices, from and to a position and a unit quaternion (x, y, z, w: the
order of geometry_msgs/Quaternion and scipy)."""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

WORKSPACE = (100.0, 100.0, 10.0)   # m: |x|, |y|, |z| of any frame a request places in the world (issue 14)
QUAT_TOL = 1e-3                    # |norm - 1| of an orientation quaternion


def position_problem(position) -> str:
    """Why a request's position cannot be used ("" if it can): outside WORKSPACE (or not finite)."""
    x = np.asarray(position, float)
    if not np.all(np.isfinite(x)) or np.any(np.abs(x) > WORKSPACE):
        return (f"{x.tolist()} outside the workspace |x|, |y| <= {WORKSPACE[0]:g} m, "
                f"|z| <= {WORKSPACE[2]:g} m")
    return ""


def quaternion_problem(quaternion, zero_is_identity: bool = True) -> str:
    """Why a request's orientation cannot be used ("" if it can): not a unit quaternion (the
    all-zero one of a default message is the identity when `zero_is_identity`)."""
    q = [float(v) for v in quaternion]
    if zero_is_identity and not any(q):
        return ""
    norm = math.sqrt(math.fsum(v * v for v in q))     # fsum: no underflow to a false zero norm
    if not abs(norm - 1.0) <= QUAT_TOL:
        return f"{q} is not a unit quaternion (norm {norm:.6g}, must be 1 within {QUAT_TOL:g})"
    return ""


def pose_problem(position, quaternion, zero_is_identity: bool = True) -> str:
    """Why a request's pose cannot be used ("" if it can): its position outside WORKSPACE, or its
    orientation not a unit quaternion. Far positions lose the millimetres of a grasp to rounding."""
    why = position_problem(position)
    if why:
        return f"position {why}"
    why = quaternion_problem(quaternion, zero_is_identity)
    return f"orientation {why}" if why else ""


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
