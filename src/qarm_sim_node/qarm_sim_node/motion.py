"""Joint motions the simulated robot follows: each is a duration and a sampler t -> (q, qd).

- `trapezoid`: point-to-point on a set of joints, bang-coast-bang within speed and acceleration
  limits, every joint arriving at the same time;
- `drive`: the differential-drive base to a pose: turn to the line, go straight, turn (the
  wheels never slip sideways);
- `trajectory`: a timed joint trajectory, cubic Hermite between points;
- `deceleration`: from the current velocity to rest within the acceleration limits.
All start and end at rest except `deceleration`, which starts moving. Each keeps a copy of its
start configuration: the servo task writes the robot's configuration in place.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from imap_robots.base import turn_drive_turn


@dataclass
class Motion:
    duration: float
    sampler: Callable[[float], tuple[np.ndarray, np.ndarray]]
    final: np.ndarray
    joints: np.ndarray | None = None  # the indices this motion drives (None: all)

    def sample(self, t: float):
        if t >= self.duration:
            return self.final.copy(), np.zeros_like(self.final)
        return self.sampler(max(t, 0.0))


def _profile_time(dist, vmax, amax):
    """Shortest time of a rest-to-rest trapezoid covering `dist` (arrays)."""
    tri = dist < vmax * vmax / amax
    return np.where(tri, 2 * np.sqrt(dist / amax), dist / vmax + vmax / amax)


def trapezoid(q0, q1, idx, vmax, amax, min_time: float = 0.0) -> Motion:
    """Move joints `idx` of q0 to q1[idx], synchronised, within |v| <= vmax and |a| <= amax."""
    q0, q1 = np.array(q0, float), np.asarray(q1, float)   # a copy: the servo writes the robot's q in place
    idx = np.asarray(idx, dtype=int)
    delta = q1[idx] - q0[idx]
    dist = np.abs(delta)
    vmax, amax = np.asarray(vmax, float), np.asarray(amax, float)
    T = float(max(min_time, _profile_time(dist, vmax, amax).max(initial=0.0)))
    final = q0.copy()
    final[idx] = q1[idx]
    if T <= 0:
        return Motion(0.0, lambda t: (final.copy(), np.zeros_like(final)), final, idx)
    # per joint: cruise speed v so that the trapezoid with acceleration amax lasts exactly T
    disc = np.maximum(amax * amax * T * T - 4 * amax * dist, 0.0)
    v = (amax * T - np.sqrt(disc)) / 2
    ta = np.where(amax > 0, v / amax, 0.0)
    sign = np.sign(delta)

    def sample(t):
        s = np.where(t < ta, 0.5 * amax * t * t,
                     np.where(t <= T - ta, v * (t - 0.5 * ta),
                              dist - 0.5 * amax * (T - t) ** 2))
        sd = np.where(t < ta, amax * t, np.where(t <= T - ta, v, amax * (T - t)))
        q, qd = q0.copy(), np.zeros_like(q0)
        q[idx] = q0[idx] + sign * s
        qd[idx] = sign * sd
        return q, qd

    return Motion(T, sample, final, idx)


def sequence(motions: list[Motion]) -> Motion:
    """Motions one after the other (each starts where the previous ended)."""
    ends = np.cumsum([m.duration for m in motions])

    def sample(t):
        k = int(np.searchsorted(ends, t, side="right"))
        if k >= len(motions):
            return motions[-1].sample(motions[-1].duration)
        return motions[k].sample(t - (ends[k - 1] if k else 0.0))

    joints = np.unique(np.concatenate([m.joints for m in motions]))
    return Motion(float(ends[-1]), sample, motions[-1].final, joints)


def parallel(motions: list[Motion], parts: list[np.ndarray], q0) -> Motion:
    """Motions on disjoint joint subsets `parts`, run at once; ends with the longest."""
    q0 = np.array(q0, float)
    final = q0.copy()
    for m, p in zip(motions, parts):
        final[p] = m.final[p]

    def sample(t):
        q, qd = q0.copy(), np.zeros_like(q0)
        for m, p in zip(motions, parts):
            mq, mqd = m.sample(t)
            q[p], qd[p] = mq[p], mqd[p]
        return q, qd

    return Motion(max([m.duration for m in motions], default=0.0), sample, final,
                  np.unique(np.concatenate(parts)))


def drive(q0, goal_xyt, base_idx, v_lin, a_lin, v_ang, a_ang) -> Motion:
    """Differential-drive base motion to (x, y, theta) through the turn-drive-turn waypoints of
    `imap_robots.base`: each leg a trapezoid, turning legs on theta, the straight one on x, y."""
    q = np.asarray(q0, float).copy()
    b = np.asarray(base_idx, dtype=int)
    legs = []
    poses = turn_drive_turn(q[b], goal_xyt)
    for pose in poses[1:]:
        target = q.copy()
        target[b] = pose
        if abs(pose[2] - q[b[2]]) > 0:   # a turn
            legs.append(trapezoid(q, target, b[2:], [v_ang], [a_ang]))
        else:                            # straight: x and y together, at the linear limits
            dist = float(np.hypot(*(pose[:2] - q[b[:2]])))
            lin = trapezoid(np.zeros(1), np.array([dist]), [0], [v_lin], [a_lin])
            legs.append(_straight(q, target, b[:2], lin))
        q = target
    return sequence(legs) if legs else trapezoid(q, q, b, [v_lin] * 3, [a_lin] * 3)


def _straight(q0, q1, xy, lin: Motion) -> Motion:
    unit = (q1[xy] - q0[xy]) / max(float(np.hypot(*(q1[xy] - q0[xy]))), 1e-12)

    def sample(t):
        s, sd = lin.sample(t)
        q, qd = q0.copy(), np.zeros_like(q0)
        q[xy] = q0[xy] + unit * s[0]
        qd[xy] = unit * sd[0]
        return q, qd

    return Motion(lin.duration, sample, q1.copy(), np.asarray(xy))


def trajectory(q0, idx, times, positions, velocities=None) -> Motion:
    """Follow timed points on joints `idx` (times from 0, positions (K, len(idx))).

    Cubic Hermite with the given velocities, or with the finite-difference ones if none."""
    q0 = np.array(q0, float)
    idx = np.asarray(idx, dtype=int)
    t = np.asarray(times, float)
    p = np.asarray(positions, float)
    if velocities is None or len(velocities) == 0:
        v = np.gradient(p, t, axis=0) if len(t) > 1 else np.zeros_like(p)
        v[0] = v[-1] = 0.0
    else:
        v = np.asarray(velocities, float)
    final = q0.copy()
    final[idx] = p[-1]

    def sample(tt):
        k = int(np.clip(np.searchsorted(t, tt, side="right") - 1, 0, len(t) - 2))
        h = t[k + 1] - t[k]
        s = (tt - t[k]) / h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        d00, d10, d01, d11 = (6 * s**2 - 6 * s) / h, 3 * s**2 - 4 * s + 1, (-6 * s**2 + 6 * s) / h, 3 * s**2 - 2 * s
        q, qd = q0.copy(), np.zeros_like(q0)
        q[idx] = h00 * p[k] + h10 * h * v[k] + h01 * p[k + 1] + h11 * h * v[k + 1]
        qd[idx] = d00 * p[k] + d10 * v[k] + d01 * p[k + 1] + d11 * v[k + 1]
        return q, qd

    if len(t) < 2:
        return Motion(0.0, lambda tt: (final.copy(), np.zeros_like(final)), final, idx)
    return Motion(float(t[-1]), sample, final, idx)


def deceleration(q0, v0, amax, joints=None) -> Motion:
    """From velocity v0 to rest, all joints together, no joint above its acceleration limit."""
    q0, v0, amax = np.array(q0, float), np.array(v0, float), np.asarray(amax, float)
    T = float(np.max(np.abs(v0) / amax, initial=0.0))
    if T <= 0:
        return Motion(0.0, lambda t: (q0.copy(), np.zeros_like(q0)), q0.copy(), joints)
    a = v0 / T
    final = q0 + v0 * T - 0.5 * a * T * T
    return Motion(T, lambda t: (q0 + v0 * t - 0.5 * a * t * t, v0 - a * t), final, joints)
