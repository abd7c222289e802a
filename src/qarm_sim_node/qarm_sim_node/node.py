"""qarm: the simulated robot (PA10-6C arm, Neobotix-class base, fingers), as a GenoM module.

`imap list --gen qarm` prints its declaration (the GenoM .gen text, rendered from `component`).

Every activity's stop codel decelerates the joints it drives within their acceleration limits,
so a new motion, `stop` or `abort_activity` halts the robot smoothly. The `time_scale` parameter
runs the simulated clock faster than the wall clock; all stamps are simulated time.

A restarted qarm starts where the robot was, not at its start configuration: each new
configuration is written to a state file (`state_file`, default `$IMAP_RUN_DIR/<instance>.json`
when `imap up` runs the graph) before it is published, and read at start (state_file.py).
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
from sensor_msgs.msg import JointState

from genom import ETHER, Activity, BadInput, Component, GenomError, Pause, Poster, Task
from imap_interfaces.srv import Goto, Stop, Track
from genom import convert
from imap_robots import joint_state, load
from imap_robots import params as P
from imap_robots.joint_state import UnknownJoint
from imap_robots.start import scene_start

from . import motion as M
from .state_file import save_state, saved_state, state_path

SPEED_TOL = 1e-3  # relative tolerance on speed limits for tracked trajectories
START_TOL = 1e-2  # rad (or m): a trajectory's first point at t = 0 must be where the robot is


class Running:
    """A motion being followed: started at simulated time t0."""

    def __init__(self, motion: M.Motion, t0: float):
        self.motion, self.t0 = motion, t0

    def done(self, t: float) -> bool:
        return t - self.t0 >= self.motion.duration


def init(m):
    robot = load(m.params.end_effector)
    q = robot.neutral()
    q[robot.base_idx] = m.params.base_pose
    if len(m.params.initial_arm) == 6:
        q[robot.arm_idx] = m.params.initial_arm
    if m.params.scene:   # its start in the scene file (this instance's entry), over base_pose
        base, arm = scene_start(m.params.scene, m.module.name)
        q[robot.base_idx] = base
        if arm is not None:
            q[robot.arm_idx] = arm
    ids = SimpleNamespace(state_file=state_path(m))
    restored = saved_state(robot, ids.state_file) if ids.state_file else None
    if restored is not None:
        q = restored
        m.module.node.get_logger().info(f"restarted where the robot was ({ids.state_file})")
    ids.saved = None
    ids.robot, ids.q, ids.qd = robot, q, np.zeros_like(q)
    ids.vmax, ids.amax = robot.vmax, robot.amax
    ids.scale = float(m.params.time_scale)
    # the simulated clock starts at the wall clock, then runs `scale` times faster than it (read
    # from the wall clock at each tick, so a late tick does not slow the simulated time down)
    ids.t = ids.t_start = time.time()
    ids.wall_start = time.monotonic()
    ids.slots = {"motion": None, "fingers": None}
    return ids


def servo(c):
    """Permanent codel of the servo task: advance the clock, follow the motions, write the state."""
    ids = c.ids
    ids.t = ids.t_start + ids.scale * (time.monotonic() - ids.wall_start)
    for run in ids.slots.values():
        if run is None:
            continue
        q, qd = run.motion.sample(ids.t - run.t0)
        j = run.motion.joints if run.motion.joints is not None else slice(None)
        ids.q[j], ids.qd[j] = q[j], qd[j]
    save_state(ids)
    c.write("state", convert.joint_state(ids.robot, ids.q, ids.qd, ids.t))


# validation (control task) ---------------------------------------------------------------------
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


# codels ----------------------------------------------------------------------------------------
def _start(a, slot, motion):
    a.ids.slots[slot] = Running(motion, a.ids.t)
    a.local.slot, a.local.t0 = slot, a.ids.t
    return "main"


def _main(a):
    ids = a.ids
    run = ids.slots[a.local.slot]
    if run is not None and not run.done(ids.t):
        return Pause("main")
    a.rep.final = convert.joint_state(ids.robot, ids.q, ids.qd, ids.t)
    a.rep.duration = ids.t - a.local.t0
    return ETHER


def _stop(a):
    """Decelerate the joints of the interrupted motion, then end (reply genom::interrupted)."""
    ids = a.ids
    slot = getattr(a.local, "slot", "motion")
    run = ids.slots.get(slot)
    if not getattr(a.local, "braking", False):
        a.local.braking = True
        if run is not None:
            j = run.motion.joints
            v0 = np.zeros_like(ids.qd)
            v0[j] = ids.qd[j]
            ids.slots[slot] = Running(M.deceleration(ids.q.copy(), v0, ids.amax, j), ids.t)
    run = ids.slots.get(slot)
    if run is not None and not run.done(ids.t):
        return Pause("stop")
    ids.slots[slot] = None
    if hasattr(a.rep, "final"):
        a.rep.final = convert.joint_state(ids.robot, ids.q, ids.qd, ids.t)
    return ETHER


def goto_motion(ids, names, positions, scale):
    robot = ids.robot
    idx = joint_state.indices(robot, list(names))
    goal = ids.q.copy()
    goal[idx] = positions
    scale = scale or 1.0  # a time scaling: speeds x scale, accelerations x scale^2
    parts, motions = [], []
    joints = np.array([i for i in idx if i not in robot.base_idx], dtype=int)
    if len(joints):
        motions.append(M.trapezoid(ids.q, goal, joints, ids.vmax[joints] * scale,
                                   ids.amax[joints] * scale**2))
        parts.append(joints)
    if any(i in robot.base_idx for i in idx):
        b = robot.base_idx
        motions.append(M.drive(ids.q, goal[b], b, P.BASE_SPEED[0] * scale, P.BASE_ACCEL[0] * scale**2,
                               P.BASE_SPEED[1] * scale, P.BASE_ACCEL[1] * scale**2))
        parts.append(b)
    return M.parallel(motions, parts, ids.q)


def goto_start(a):
    return _start(a, "motion", goto_motion(a.ids, a.req.target.name, a.req.target.position,
                                           a.req.speed_scale))


def fingers_start(a):
    return _start(a, "fingers", goto_motion(a.ids, a.req.target.name, a.req.target.position,
                                            a.req.speed_scale))


def track_start(a):
    ids = a.ids
    traj = a.req.trajectory
    idx = joint_state.indices(ids.robot, list(traj.joint_names))
    times = np.array([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9 for p in traj.points])
    pos = np.array([p.positions for p in traj.points], dtype=float)
    vel = np.array([p.velocities for p in traj.points], dtype=float) \
        if all(len(p.velocities) == len(idx) for p in traj.points) else None
    if times[0] > 0:
        times = np.concatenate([[0.0], times])
        pos = np.vstack([ids.q[idx], pos])
        vel = None if vel is None else np.vstack([np.zeros(len(idx)), vel])
    return _start(a, "motion", M.trajectory(ids.q, idx, times, pos, vel))


def stop_start(a):
    ids = a.ids
    run = ids.slots["motion"]
    a.local.slot, a.local.t0 = "motion", ids.t
    if run is None or run.done(ids.t):
        ids.slots["motion"] = None
        return _main(a)
    a.local.braking = False
    return "brake"


def stop_brake(a):
    result = _stop(a)
    if result == ETHER:
        a.rep.duration = a.ids.t - a.local.t0
    return result


MOTIONS = ["goto", "track", "stop"]

component = Component(
    name="qarm",
    parameters={"end_effector": "gripper3", "period": 0.01, "time_scale": 1.0,
                "base_pose": [0.0, 0.0, 0.0], "initial_arm": [0.0], "state_file": "", "scene": ""},
    init=init,
    posters=[Poster("state", JointState)],
    tasks=[Task("servo", period=0.01, permanent=servo, period_parameter="period")],
    services=[
        Activity("goto", Goto, task="servo", interrupts=MOTIONS, validate=check_goto,
                 throws=["unknown_joint", "joint_limit"],
                 codels={"start": goto_start, "main": _main, "stop": _stop}),
        Activity("track", Track, task="servo", interrupts=MOTIONS, validate=check_track,
                 throws=["unknown_joint", "joint_limit", "speed_limit", "not_time_ordered",
                         "nonholonomic", "start_mismatch"],
                 codels={"start": track_start, "main": _main, "stop": _stop}),
        Activity("stop", Stop, task="servo", interrupts=MOTIONS,
                 codels={"start": stop_start, "brake": stop_brake, "stop": _stop}),
        Activity("move_fingers", Goto, task="servo", interrupts=["move_fingers"],
                 validate=check_fingers, throws=["unknown_joint", "joint_limit"],
                 codels={"start": fingers_start, "main": _main, "stop": _stop}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
