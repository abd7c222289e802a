"""Time parameterisation of joint waypoints: TOPP-RA (toppra) within speed and acceleration
limits, each segment from rest to rest, so the tool keeps to its straight segments at corners. A
two-waypoint segment is a straight line timed in closed form (line_trajectory); when toppra finds no
parameterisation of the spline through a segment's waypoints (its numerics: a badly conditioned
path), the segment is timed waypoint to waypoint, resting at each (slower, always feasible)."""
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
    if len(w) == 2:
        return line_trajectory(w[0], w[1], vmax, amax, dt)
    ss = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(w, axis=0) / vmax).max(1))])
    ss /= ss[-1]
    path = toppra.SplineInterpolator(ss, w)
    vel = toppra.constraint.JointVelocityConstraint(np.stack([-vmax, vmax], 1) * MARGIN)
    acc = toppra.constraint.JointAccelerationConstraint(np.stack([-amax, amax], 1) * MARGIN)
    gridpoints = np.unique(np.concatenate([ss, np.linspace(0, 1, 101)]))
    algo = toppra.algorithm.TOPPRA([vel, acc], path, gridpoints=gridpoints,
                                   parametrizer="ParametrizeConstAccel")
    traj = algo.compute_trajectory(0.0, 0.0)
    if traj is None:   # the spline through them defeats toppra's numerics: rest at each waypoint
        return concatenate([line_trajectory(w[k], w[k + 1], vmax, amax, dt) for k in range(len(w) - 1)])
    T = float(traj.duration)
    times = np.append(np.arange(0.0, T, dt), T)
    if len(times) > 2 and times[-1] - times[-2] < 1e-6:
        times = times[:-1]
    return times, traj(times), traj(times, 1)


def line_trajectory(a, b, vmax: np.ndarray, amax: np.ndarray, dt: float = DT):
    """Rest-to-rest time-optimal motion on the straight joint-space line a -> b (times, q, qd): the
    trapezoidal (or triangular) profile of the path parameter s in [0, 1] whose speed and
    acceleration the most limited joint allows (closed form: toppra's numerics fail on short lines)."""
    d = np.asarray(b, float) - np.asarray(a, float)
    moving = np.abs(d) > 0
    vs = np.min(MARGIN * vmax[moving] / np.abs(d[moving]))    # ds/dt
    acc = np.min(MARGIN * amax[moving] / np.abs(d[moving]))   # d2s/dt2
    ta = min(vs / acc, np.sqrt(1.0 / acc))                    # accelerating (a triangle when it never cruises)
    top = acc * ta                                            # the top speed reached
    T = 2 * ta + (1.0 - acc * ta * ta) / top
    times = np.append(np.arange(0.0, T, dt), T)
    if len(times) > 2 and times[-1] - times[-2] < 1e-6:
        times = times[:-1]
    up, down = np.minimum(times, ta), np.clip(times - (T - ta), 0.0, ta)
    s_ = 0.5 * acc * up ** 2 + top * np.clip(times - ta, 0.0, T - 2 * ta) + (top * down - 0.5 * acc * down ** 2)
    sd = np.where(times < ta, acc * times, np.where(times > T - ta, acc * (T - times), top))
    return times, a + np.clip(s_, 0.0, 1.0)[:, None] * d, sd[:, None] * d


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
