"""The robots gP plans for: several instances of qarm in one graph (GenoM: several instances of a
component; thesis 2.4's two robots). A request names its robot (`robot`: an instance such as qarm2;
empty: the first, parameter `qarm`); gP plans from that robot's /<robot>/state, and every other
robot, where its own state poster puts it, is an obstacle (imap_robots.bodies: its links as convex
meshes), so neither robot's plan runs through the other.
"""
from __future__ import annotations

import numpy as np

from genom import BadInput, GenomError, convert
from imap_interfaces.msg import ObjectModel
from imap_robots import Human, load
from imap_robots.bodies import link_obstacles

from .world import WorldObject

INPUTS = (("qarm", "state"), ("qarm2", "state2"))   # (module parameter naming the instance, input)


def instances(a) -> dict[str, str]:
    """{robot instance: the input reading its state} (a context without parameters: qarm alone)."""
    params = getattr(a, "params", None)
    return {getattr(params, p, p): inp for p, inp in (INPUTS if params is not None else INPUTS[:1])}


def named(a, name: str) -> str:
    """The request's robot instance (empty: the first); genom::bad_input for an unknown one."""
    name = name or next(iter(instances(a)))
    if name not in instances(a):
        raise BadInput(f"unknown robot {name!r} (one of {sorted(instances(a))})")
    return name


def state(a, name: str):
    """The latest /<robot>/state of the request's robot (None before the first). A robot the request
    names must have one: its state is waited for (genom's INPUT_WAIT), then gp::no_robot_state."""
    instance = named(a, name)
    msg = a.expect(instances(a)[instance]) if name else a.read(instances(a)[instance])
    if msg is None and name:
        raise GenomError("gp::no_robot_state", f"nothing received on /{instance}/state")
    return msg


def end_effector(msg) -> str:
    """The end effector of a robot state, from its finger joints."""
    return "barrett" if any(n.startswith("bh_") for n in msg.name) else "gripper3"


def configurations(a):
    """(instance, robot model, configuration) of every robot whose state gP has."""
    for instance, inp in instances(a).items():
        msg = a.read(inp)
        if msg is None:
            continue
        robot = load(end_effector(msg))
        try:
            yield instance, robot, convert.configuration(robot, msg)
        except ValueError:
            continue


def tools(a) -> dict[str, np.ndarray]:
    """{robot instance: its tool frame in the world (4x4)} at its current state."""
    return {instance: robot.frame_pose(q, "tool") for instance, robot, q in configurations(a)}


def others(a, name: str) -> dict[str, WorldObject]:
    """Every robot but the request's, at its current state, and the human's body where /human/pose
    puts it (imap_robots.Human), as fixed obstacles {id: WorldObject}."""
    me, out = named(a, name), {}
    stand = a.read("human") if hasattr(getattr(a, "params", None), "human") else None
    if stand is not None:
        p, q = stand.pose.position, stand.pose.orientation
        for part, v, f, pose in Human((p.x, p.y, 2 * np.arctan2(q.z, q.w))).body_meshes():
            out[part] = WorldObject(ObjectModel(id=part, fixed=True, pose=convert.pose_msg(pose)), v, f)
    for instance, robot, q in configurations(a):
        if instance == me:
            continue
        for link, v, f, pose in link_obstacles(robot, q, instance):
            out[link] = WorldObject(ObjectModel(id=link, fixed=True, pose=convert.pose_msg(pose)), v, f)
    return out
