"""xarm's trajectory time planner: untimed path -> straight tool segments -> timed trajectory."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import cartesian, timing


@dataclass
class Plan:
    times: np.ndarray        # (N,) s from 0
    positions: np.ndarray    # (N, nq)
    velocities: np.ndarray   # (N, nq)
    max_deviation: float     # m, tool distance from its straight segments (cartesian ones)
    cartesian_segments: int
    joint_segments: int

    @property
    def duration(self) -> float:
        return float(self.times[-1])


def plan(robot, configs, vmax, amax, speed_scale: float = 1.0, joint_space: bool = False) -> Plan:
    """Time-optimal trajectory through `configs` (K, nq), tool in straight lines between them
    (or the arm in joint space)."""
    scale = speed_scale or 1.0
    segs = cartesian.straight_path(robot, configs, joint_space)
    if not segs:
        q = np.asarray(configs, float)[:1]
        return Plan(np.zeros(1), q, np.zeros_like(q), 0.0, 0, 0)
    # a speed scale s is a time scaling: speeds x s, accelerations x s^2, durations / s
    pieces = [timing.segment_trajectory(s.waypoints, vmax * scale, amax * scale**2) for s in segs]
    data = robot.data()
    worst = 0.0
    for seg, (t, q, _) in zip(segs, pieces):
        if seg.kind == "cartesian":
            worst = max(worst, cartesian.deviation(robot, q, seg.waypoints[0], seg.waypoints[-1], data))
    times, q, qd = timing.concatenate(pieces)
    return Plan(times, q, qd, worst, sum(s.kind == "cartesian" for s in segs),
                sum(s.kind == "joint" for s in segs))
