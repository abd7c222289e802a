"""xarm: trajectory time planning and execution of the arm (thesis 5.2.3), as a GenoM module.

`imap list --gen xarm` prints its declaration (the GenoM .gen text, rendered from `component`).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from genom import ETHER, Activity, BadInput, Client, Component, GenomError, Input, Pause, Poster, Task
from imap_interfaces.srv import Stop, Track, TrackPath
from genom import convert
from imap_robots import joint_state, load
from imap_robots.joint_state import UnknownJoint

from .planner import plan

START_TOL = 1e-3  # rad: a path starting farther from the robot gets the robot's pose prepended
MIN_SPEED_SCALE = 0.01   # slower would time a trajectory without end
MAX_POINTS = 10_000      # configurations of a path


def init(m):
    ids = SimpleNamespace()
    ids.robot = load(m.params.end_effector)
    ids.vmax, ids.amax = ids.robot.vmax, ids.robot.amax
    return ids


def check(c):
    """An untimed path (positions only) of known, distinct joints within their limits, at a
    speed scale of 0 (meaning 1) or in [MIN_SPEED_SCALE, 1]."""
    path, robot = c.req.path, c.ids.robot
    scale = c.req.speed_scale
    if scale != 0 and not MIN_SPEED_SCALE <= scale <= 1.0:
        raise BadInput(f"speed_scale {scale} not in [{MIN_SPEED_SCALE:g}, 1] (0: 1)")
    if not path.points or len(path.points) > MAX_POINTS:
        raise BadInput(f"{len(path.points)} path points (1 to {MAX_POINTS})")
    try:
        idx = joint_state.indices(robot, list(path.joint_names))
    except UnknownJoint as e:
        raise GenomError("xarm::unknown_joint", str(e)) from None
    for k, p in enumerate(path.points):
        if len(p.positions) != len(idx):
            raise BadInput(f"point {k}: {len(p.positions)} positions for {len(idx)} joints")
        if len(p.velocities) or len(p.accelerations) or len(p.effort):
            raise BadInput(f"point {k}: a path has positions only (xarm times it)")
        bad = joint_state.limit_violations(robot, idx, p.positions)
        if bad:
            raise GenomError("xarm::joint_limit", f"point {k}: {bad}")


def to_trajectory(robot, p) -> JointTrajectory:
    traj = JointTrajectory(joint_names=list(robot.names))
    for t, q, qd in zip(p.times, p.positions, p.velocities):
        sec = int(t)
        pt = JointTrajectoryPoint(positions=q.tolist(), velocities=qd.tolist())
        pt.time_from_start.sec, pt.time_from_start.nanosec = sec, int(round((t - sec) * 1e9)) % 10**9
        traj.points.append(pt)
    return traj


def start(a):
    ids, robot = a.ids, a.ids.robot
    state = a.expect("state")   # a respawned xarm may not have qarm's latched state yet: wait for it
    if state is None:
        raise GenomError("xarm::no_robot_state", "nothing received on the qarm state poster yet")
    current = convert.configuration(robot, state)
    idx = joint_state.indices(robot, list(a.req.path.joint_names))
    configs = []
    for p in a.req.path.points:  # joints the path does not name keep the robot's value
        q = (configs[-1] if configs else current).copy()
        q[idx] = p.positions
        configs.append(q)
    if np.abs(configs[0] - current).max() > START_TOL:
        configs.insert(0, current)
    p = plan(robot, np.array(configs), ids.vmax, ids.amax, a.req.speed_scale, a.req.joint_space)
    a.rep.trajectory = to_trajectory(robot, p)
    a.rep.duration, a.rep.max_deviation = p.duration, p.max_deviation
    a.rep.cartesian_segments = p.cartesian_segments
    a.write("trajectory", a.rep.trajectory)
    if a.req.dry_run:
        a.rep.final = convert.joint_state(robot, p.positions[-1])
        return ETHER
    return "execute"


def execute(a):
    a.local.track = a.call("track", Track.Request(trajectory=a.rep.trajectory))
    return Pause("wait")


def wait(a):
    if not a.local.track.done():
        return Pause("wait")
    reply = a.local.track.result()
    if not reply.success:
        raise GenomError("xarm::execution_failed", f"{reply.exception}: {reply.detail}")
    a.rep.final = reply.final
    return ETHER


def stop(a):
    """Interrupted while executing: stop the arm (qarm decelerates), then end."""
    if not hasattr(a.local, "track"):
        return ETHER
    if not hasattr(a.local, "stopping"):
        a.local.stopping = a.call("stop", Stop.Request())
    return ETHER if a.local.stopping.done() else Pause("stop")


component = Component(
    name="xarm",
    parameters={"end_effector": "gripper3", "qarm": "qarm"},
    init=init,
    inputs=[Input("state", "/{qarm}/state", JointState, at_start=True)],
    clients=[Client("track", Track, "/{qarm}/track"), Client("stop", Stop, "/{qarm}/stop")],
    posters=[Poster("trajectory", JointTrajectory)],
    tasks=[Task("exec", period=0.01)],
    services=[
        Activity("track_path", TrackPath, task="exec", interrupts=["track_path"], validate=check,
                 throws=["unknown_joint", "joint_limit", "no_robot_state", "execution_failed"],
                 codels={"start": start, "execute": execute, "wait": wait, "stop": stop}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
