"""qarm: the simulated robot (PA10-6C arm, Neobotix-class base, fingers), as a GenoM module.

`imap list --gen qarm` prints its declaration (the GenoM .gen text, rendered from `component`).

Every activity's stop codel decelerates the joints it drives within their acceleration limits,
so a new motion, `stop` or `abort_activity` halts the robot smoothly. The `time_scale` parameter
runs the simulated clock faster than the wall clock; all stamps are simulated time.

A restarted qarm starts where the robot was, not at its start configuration: each new
configuration is written to a state file (`state_file`, default `$IMAP_RUN_DIR/<instance>.json`
when `imap up` runs the graph) before it is published, and read at start (state_file.py).
The state poster is written every period while the robot moves, and every REST_PERIOD s at rest:
every module of the graph reads it, and a still robot at 100 Hz woke each of them 100 times a second.
The requests' checks (validators) are checks.py; the motions (trapezoids, drives, trajectories,
decelerations) motion.py.
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
from sensor_msgs.msg import JointState

from genom import ETHER, Activity, Component, Pause, Poster, Task, convert
from imap_interfaces.srv import Goto, Stop, Track
from imap_robots import joint_state, load
from imap_robots import params as P
from imap_robots.start import scene_start

from . import motion as M
from .checks import check_fingers, check_goto, check_track
from .state_file import save_state, saved_state, state_path

REST_PERIOD = 0.1   # s between state writes while nothing moves (a write every period while anything does)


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
    ids.written, ids.written_at = None, -np.inf   # the last (q, qd) written, when (wall clock)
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
    still = ids.written is not None and np.array_equal(ids.q, ids.written[0]) and np.array_equal(ids.qd, ids.written[1])
    now = time.monotonic()
    if still and now - ids.written_at < REST_PERIOD:
        return
    ids.written, ids.written_at = (ids.q.copy(), ids.qd.copy()), now
    c.write("state", convert.joint_state(ids.robot, ids.q, ids.qd, ids.t))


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
    # the motion's own duration: the codel may see its end a few ticks late on a loaded machine
    a.rep.duration = run.motion.duration if run is not None else ids.t - a.local.t0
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
        Activity("stop", Stop, task="servo", interrupts=MOTIONS, queues=["stop"],   # a stop waits for a stop
                 codels={"start": stop_start, "brake": stop_brake, "stop": _stop}),
        Activity("move_fingers", Goto, task="servo", interrupts=["move_fingers"],
                 validate=check_fingers, throws=["unknown_joint", "joint_limit"],
                 codels={"start": fingers_start, "main": _main, "stop": _stop}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
