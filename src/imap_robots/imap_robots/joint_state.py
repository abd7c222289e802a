"""Whole-robot configurations as sensor_msgs/JointState (names: base_x, base_y, base_theta,
j1..j6, finger joints), and back."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from sensor_msgs.msg import JointState


class UnknownJoint(ValueError):
    pass


def stamp(seconds: float) -> Time:
    sec = int(np.floor(seconds))
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


def seconds(t: Time) -> float:
    return t.sec + t.nanosec * 1e-9


def to_msg(robot, q, qd=None, t: float | None = None) -> JointState:
    msg = JointState(name=list(robot.names), position=[float(x) for x in q])
    if qd is not None:
        msg.velocity = [float(x) for x in qd]
    if t is not None:
        msg.header.stamp = stamp(t)
    return msg


def indices(robot, names) -> np.ndarray:
    """Indices of joint names in the robot's configuration; UnknownJoint for a stranger."""
    unknown = [n for n in names if n not in robot.index]
    if unknown:
        raise UnknownJoint(f"unknown joint(s) {unknown}; known: {', '.join(robot.names)}")
    if len(set(names)) != len(names):
        raise UnknownJoint(f"repeated joint names in {list(names)}")
    return np.array([robot.index[n] for n in names], dtype=int)


def from_msg(robot, msg: JointState, base=None) -> np.ndarray:
    """A full configuration: `base` (or the robot's neutral) with the message's joints set."""
    q = robot.neutral() if base is None else np.array(base, dtype=float)
    if len(msg.position) != len(msg.name):
        raise ValueError(f"{len(msg.name)} names but {len(msg.position)} positions")
    q[indices(robot, list(msg.name))] = msg.position
    return q


def limit_violations(robot, idx, positions, tol: float = 1e-9) -> str:
    """'' if every position is within its joint's limits, else which ones are not."""
    pos = np.asarray(positions, dtype=float)
    out = (pos < robot.lower[idx] - tol) | (pos > robot.upper[idx] + tol)
    return "; ".join(f"{robot.names[i]}={p:.4g} not in [{robot.lower[i]:.4g}, {robot.upper[i]:.4g}]"
                     for i, p in zip(np.asarray(idx)[out], pos[out]))
