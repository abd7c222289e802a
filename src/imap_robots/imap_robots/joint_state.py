"""Whole-robot configurations by joint name (base_x, base_y, base_theta, j1..j6, finger joints):
indices and limits. The JointState messages themselves are genom.convert's."""
from __future__ import annotations

import numpy as np


class UnknownJoint(ValueError):
    pass


def indices(robot, names) -> np.ndarray:
    """Indices of joint names in the robot's configuration; UnknownJoint for a stranger."""
    unknown = [n for n in names if n not in robot.index]
    if unknown:
        raise UnknownJoint(f"unknown joint(s) {unknown}; known: {', '.join(robot.names)}")
    if len(set(names)) != len(names):
        raise UnknownJoint(f"repeated joint names in {list(names)}")
    return np.array([robot.index[n] for n in names], dtype=int)


def limit_violations(robot, idx, positions, tol: float = 1e-9) -> str:
    """'' if every position is within its joint's limits, else which ones are not."""
    pos = np.asarray(positions, dtype=float)
    out = (pos < robot.lower[idx] - tol) | (pos > robot.upper[idx] + tol)
    return "; ".join(f"{robot.names[i]}={p:.4g} not in [{robot.lower[i]:.4g}, {robot.upper[i]:.4g}]"
                     for i, p in zip(np.asarray(idx)[out], pos[out]))
