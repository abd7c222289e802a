"""What gP's codels read, as arrays: the objects a request names (ObjMod's poster through the
world model, world.py; or the request's own mesh) and the robot's configuration (/qarm/state,
the request's joints over it). The start codel `waiting` lets a request wait for ObjMod's poster.
"""
from __future__ import annotations

import numpy as np

from genom import BadInput, GenomError, Pause, convert

from . import robots

WORLD_WAIT = 5.0   # s a request waits for ObjMod's poster to hold the objects it names (a graph just started)


def waiting(*fields):
    """The start codel: Pause until the poster holds the objects named by the request's `fields`
    (or WORLD_WAIT s passed: the request then says which is unknown), then plan."""
    def start(a):
        names = {getattr(a.req, f) for f in fields} - {""}
        if not names:
            return "plan"
        objects = a.wait_poster("objects", lambda m: names <= a.ids.world.known(m), WORLD_WAIT,
                                on_timeout=lambda m: m)
        return objects if isinstance(objects, Pause) else "plan"
    return start


def known(objs, object_id) -> None:
    if object_id not in objs:
        raise GenomError("gp::unknown_object", f"no object {object_id!r} on /objmod/objects (known: {sorted(objs)})")


def target(a, objs, object_id, pose=None):
    """(planning model, repair note, 4x4 pose) of the request's object: ObjMod's (by id, taken
    out of `objs`) or the request's mesh (its flat arrays, else its shape_msgs/Mesh) at `pose`."""
    if not object_id:
        model, note = a.ids.world.mesh_model(*convert.mesh_of(a.req))
        return model, note, (np.eye(4) if pose is None else convert.pose_matrix(pose))
    known(objs, object_id)
    o = objs.pop(object_id)
    return (*a.ids.world.model(o), o.pose)


def state(a):
    """The /<robot>/state of the request's robot (robots.py)."""
    return robots.state(a, getattr(a.req, "robot", ""))


def objects(a, extra=()):
    """ObjMod's objects (a held one at its leader's tool where gP's state of that robot puts it:
    the robot and what it holds seen at the same instant) and the request's extra obstacles."""
    poster = a.read("objects")
    held = poster is not None and any(o.held_by for o in poster.objects)
    return a.ids.world.update(poster, extra, robots.tools(a) if held else None)


def world(a, extra=()):
    """ObjMod's world, the request's extra obstacles and every other robot where it is (robots.py)."""
    return {**objects(a, extra), **robots.others(a, getattr(a.req, "robot", ""))}


def current(a, robot, msg=None):
    """The robot's configuration: `msg`'s joints over the current state (/<robot>/state)."""
    now = state(a)
    q = robot.neutral()
    if now is not None:
        try:
            q = convert.configuration(robot, now)
        except ValueError:
            pass  # a state of another end effector
    if msg is not None and msg.name:
        try:
            q = convert.configuration(robot, msg, q)
        except ValueError as e:
            raise BadInput(str(e)) from None
    return q


def base(a, robot):
    """The base pose of the current state, None if there is none (or it is another robot's)."""
    now = state(a)
    try:
        return None if now is None else convert.configuration(robot, now)[robot.base_idx]
    except ValueError:
        return None
