"""qarm's request checks (validators, run by the control task: a refused request changes
nothing; genom::bad_input or a named qarm:: exception): joint names known, positions within the
joint limits, speed scales, and a tracked trajectory's times, speeds and base motion (a
differential drive does not slide sideways).
"""
from __future__ import annotations

import numpy as np

from genom import BadInput, GenomError
from imap_robots import joint_state
from imap_robots.joint_state import UnknownJoint

SPEED_TOL = 1e-3  # relative tolerance on speed limits for tracked trajectories
START_TOL = 1e-2  # rad (or m): a trajectory's first point at t = 0 must be where the robot is
MIN_SPEED_SCALE = 0.01   # a goto's speed_scale is 0 (meaning 1) or in [0.01, 1]: never an endless motion
MAX_POINTS = 100_000     # points of a tracked trajectory
MAX_DURATION = 3600.0    # s (simulated) of a tracked trajectory


def check_speed_scale(scale: float) -> None:
    if scale != 0 and not MIN_SPEED_SCALE <= scale <= 1.0:
        raise BadInput(f"speed_scale {scale} not in [{MIN_SPEED_SCALE:g}, 1] (0: 1)")


def _same_length(what: str, names, values) -> None:
    """An optional array of a request: empty, or one value per joint name."""
    if len(values) not in (0, len(names)):
        raise BadInput(f"{what}: {len(values)} values for {len(names)} joint names (give none or one each)")


def _target(c, names, positions):
    robot = c.ids.robot
    try:
        idx = joint_state.indices(robot, list(names))
    except UnknownJoint as e:
        raise GenomError("qarm::unknown_joint", str(e)) from None
    pos = np.asarray(positions, dtype=float)
    if len(pos) != len(idx):
        raise BadInput(f"{len(idx)} joint names but {len(pos)} positions")
    bad = joint_state.limit_violations(robot, idx, pos)
    if bad:
        raise GenomError("qarm::joint_limit", bad)
    return idx, pos


def check_goto(c):
    """Speed scale, names known and not repeated, one position each (velocity and effort of the
    target are not read: empty or one each), within the joint limits."""
    check_speed_scale(c.req.speed_scale)
    target = c.req.target
    if not target.name:
        raise BadInput("empty target")
    _same_length("target velocity", target.name, target.velocity)
    _same_length("target effort", target.name, target.effort)
    _target(c, target.name, target.position)


def check_fingers(c):
    check_goto(c)
    arm = set(c.req.target.name) - set(c.ids.robot.finger_names)
    if arm:
        raise GenomError("qarm::unknown_joint", f"move_fingers moves fingers only, not {sorted(arm)}")


def _times(points) -> np.ndarray:
    bad = [k for k, p in enumerate(points) if not 0 <= p.time_from_start.nanosec < 10**9]
    if bad:
        raise BadInput(f"point {bad[0]}: time_from_start.nanosec must be in [0, 1e9)")
    times = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in points])
    if times[-1] > MAX_DURATION:
        raise BadInput(f"the trajectory lasts {times[-1]:.6g} s > {MAX_DURATION:g} s")
    return times


def check_track(c):
    traj = c.req.trajectory
    if not traj.points or len(traj.points) > MAX_POINTS:
        raise BadInput(f"{len(traj.points)} trajectory points (1 to {MAX_POINTS})")
    if not traj.joint_names:
        raise BadInput("no joint names")
    idx, _ = _target(c, traj.joint_names, traj.points[0].positions)
    for k, p in enumerate(traj.points):
        for what in ("velocities", "accelerations", "effort"):
            _same_length(f"point {k} {what}", traj.joint_names, getattr(p, what))
    times = _times(traj.points)
    if times[0] < 0 or np.any(np.diff(times) <= 0):
        raise GenomError("qarm::not_time_ordered", f"times must increase strictly from >= 0: {times[:8]}")
    pos = np.array([_target(c, traj.joint_names, p.positions)[1] for p in traj.points])
    q_now = c.ids.q[idx]
    ids = c.ids
    if times[0] == 0:
        gap = np.abs(pos[0] - q_now)
        if gap.max() > START_TOL:
            j = int(gap.argmax())
            raise GenomError("qarm::start_mismatch",
                             f"first point has {traj.joint_names[j]}={pos[0, j]:.4g}, robot is at {q_now[j]:.4g}")
    else:
        times = np.concatenate([[0.0], times])
        pos = np.vstack([q_now, pos])
    speed = np.abs(np.diff(pos, axis=0)) / np.diff(times)[:, None]
    given = np.array([p.velocities for p in traj.points if len(p.velocities)])
    vmax = ids.vmax[idx] * (1 + SPEED_TOL) + 1e-9
    for label, v in (("between points", speed), ("given", np.abs(given) if len(given) else None)):
        if v is not None and np.any(v > vmax):
            k, j = np.unravel_index(np.argmax(v / vmax), v.shape)
            raise GenomError("qarm::speed_limit", f"{traj.joint_names[j]} at {v[k, j]:.4g} "
                             f"> {ids.vmax[idx][j]:.4g} ({label}, segment {k})")
    base = [list(idx).index(i) for i in ids.robot.base_idx if i in idx]
    if len(base) == 3:  # differential drive: no sideways motion of the base
        xy, th = pos[:, base[:2]], pos[:, base[2]]
        step = np.diff(xy, axis=0)
        mid = (th[1:] + th[:-1]) / 2
        lateral = np.abs(-np.sin(mid) * step[:, 0] + np.cos(mid) * step[:, 1])
        if np.any(lateral > 1e-3 + 0.05 * np.linalg.norm(step, axis=1)):
            raise GenomError("qarm::nonholonomic", f"the base would slide sideways by up to "
                             f"{lateral.max():.3g} m in one segment")
