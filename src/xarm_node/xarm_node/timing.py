"""Time parameterisation of joint waypoints: TOPP-RA (toppra) within speed and acceleration
limits, each segment from rest to rest, so the tool keeps to its straight segments at corners."""
from __future__ import annotations

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint

toppra.setup_logging("WARNING")
MARGIN = 0.97  # plan at this fraction of the limits: the samples then stay within them
DT = 0.02      # s between output samples


def segment_trajectory(waypoints: np.ndarray, vmax: np.ndarray, amax: np.ndarray, dt: float = DT):
    """Rest-to-rest time-optimal motion along waypoints (K, n) -> (times, q, qd), times from 0."""
    w = np.asarray(waypoints, dtype=float)
    step = np.abs(np.diff(w, axis=0)) / vmax
    keep = np.concatenate([[True], step.max(1) > 1e-12])
    w = w[keep]
    if len(w) < 2:
        return np.zeros(1), w[:1], np.zeros_like(w[:1])
    ss = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(w, axis=0) / vmax).max(1))])
    ss /= ss[-1]
    path = toppra.SplineInterpolator(ss, w) if len(w) > 2 else _Line(w)
    vel = toppra.constraint.JointVelocityConstraint(np.stack([-vmax, vmax], 1) * MARGIN)
    acc = toppra.constraint.JointAccelerationConstraint(np.stack([-amax, amax], 1) * MARGIN)
    gridpoints = np.unique(np.concatenate([ss, np.linspace(0, 1, 101)]))
    algo = toppra.algorithm.TOPPRA([vel, acc], path, gridpoints=gridpoints,
                                   parametrizer="ParametrizeConstAccel")
    traj = algo.compute_trajectory(0.0, 0.0)
    if traj is None:
        raise RuntimeError("toppra found no parameterisation")
    T = float(traj.duration)
    times = np.append(np.arange(0.0, T, dt), T)
    if len(times) > 2 and times[-1] - times[-2] < 1e-6:
        times = times[:-1]
    return times, traj(times), traj(times, 1)


class _Line:
    """A straight joint-space path for toppra (what a 2-point spline would be)."""

    def __init__(self, w):
        self.a, self.b = w[0], w[1]
        self.dof = len(self.a)
        self.path_interval = np.array([0.0, 1.0])
        self.duration = 1.0

    def __call__(self, s, order=0):
        s = np.atleast_1d(s)
        if order == 0:
            return self.a + s[:, None] * (self.b - self.a)
        if order == 1:
            return np.repeat((self.b - self.a)[None], len(s), 0)
        return np.zeros((len(s), self.dof))

    @property
    def waypoints(self):
        return np.array([0.0, 1.0]), np.stack([self.a, self.b])


def concatenate(pieces):
    """Trajectory pieces (times, q, qd) one after the other -> one (times, q, qd)."""
    times, qs, qds, t0 = [], [], [], 0.0
    for k, (t, q, qd) in enumerate(pieces):
        start = 0 if k == 0 else 1  # a piece's first sample is the previous one's last
        times.append(t[start:] + t0)
        qs.append(q[start:])
        qds.append(qd[start:])
        t0 += t[-1]
    return np.concatenate(times), np.concatenate(qs), np.concatenate(qds)
