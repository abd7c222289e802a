"""IMAP: the supervisor (thesis chapter 2, Fig. 2.3) as a GenoM module.

`imap list --gen imap` prints its declaration (the GenoM .gen text, rendered from `component`).

Each state of the machine sends its operator's request (built here from what earlier states
returned), waits for the reply and moves on the reply's flag. Every call is written to the poster
/imap/state. Aborting the activity stops the robot (qarm stop).
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
from sensor_msgs.msg import JointState

from genom import ETHER, Activity, BadInput, Client, Component, GenomError, Input, Pause, Poster, Task
from imap_interfaces.msg import ImapState, Objects, OperatorCall
from imap_interfaces.srv import (Attach, CheckCompatibility, Close, Detach, Open, PickAndPlace, PlanGraspSet,
                                 PlanPath, StablePlacements, Stop, TrackPath)

from . import fsm

APPROACH = 0.08        # m: pre-grasp distance along the tool's Z
RETREAT = 0.08
GRASP_SET = 10         # grasps asked of SG_op
INTENSITY = 0.5        # fingm squeeze
WORLD_WAIT = 5.0       # s to wait for ObjMod's world to hold the object
HOME_ARM = (0.0, 0.5, -2.0, 0.0, -1.0, 0.0)   # the folded arm (imap_robots Robot.neutral)

CLIENTS = [Client("SG_op", PlanGraspSet, "/{gp}/plan_grasp_set"),
           Client("SP_op", StablePlacements, "/{gp}/stable_placements"),
           Client("CT_op", CheckCompatibility, "/{gp}/check_compatibility"),
           Client("PP_op", PlanPath, "/{gp}/plan_path"),
           Client("xarm", TrackPath, "/{xarm}/track_path"),
           Client("close", Close, "/{fingm}/close"), Client("open", Open, "/{fingm}/open"),
           Client("attach", Attach, "/{objmod}/attach"), Client("detach", Detach, "/{objmod}/detach"),
           Client("stop", Stop, "/{qarm}/stop")]


def init(m):
    return SimpleNamespace(state=ImapState())


def check(c):
    r = c.req
    if not r.object_id:
        raise BadInput("no object_id")
    if r.end_effector not in ("", "gripper3", "barrett"):
        raise BadInput(f"unknown end effector {r.end_effector!r}")
    q = r.target.orientation
    if not r.support_id and abs(np.linalg.norm([q.x, q.y, q.z, q.w]) - 1.0) > 1e-3:
        raise BadInput("target orientation is not a unit quaternion")


# requests of each state, from what the earlier ones returned (a.local) -------------------------------
def _arm_and_base(config: JointState) -> JointState:
    """A configuration without its finger joints (the fingers stay as they are: fingm moves them)."""
    keep = [(n, p) for n, p in zip(config.name, config.position) if not n.startswith(("finger", "bh_"))]
    return JointState(name=[n for n, _ in keep], position=[p for _, p in keep])


def request(a, row):
    r, s = a.req, a.local
    ee = r.end_effector or "gripper3"
    if row.state == "placements":
        return "SP_op", StablePlacements.Request(object_id=r.object_id, support_id=r.support_id,
                                                 near=r.target.position, yaw=_yaw(r.target), max_placements=5)
    if row.state == "grasps":
        # OD_op within SG_op: when the whole object gives no grasp, its components (Alg. 15)
        return "SG_op", PlanGraspSet.Request(object_id=r.object_id, end_effector=ee, seed=r.seed,
                                             max_grasps=GRASP_SET, decomposition="inertial_axes")
    if row.state == "compatibility":
        return "CT_op", CheckCompatibility.Request(object_id=r.object_id, grasp=s.grasps[s.k],
                                                   target=s.target, seed=r.seed)
    if row.state == "transit":
        return "PP_op", PlanPath.Request(goal=s.grasps[s.k].configuration, end_effector=ee,  # fingers: pre-shape
                                         approach=APPROACH, seed=r.seed)
    if row.state in ("approach", "carry", "leave"):
        return "xarm", TrackPath.Request(path=s.path, joint_space=True)
    if row.state == "close":
        return "close", Close.Request(object_id=r.object_id, intensity=INTENSITY)
    if row.state == "attach":
        return "attach", Attach.Request(id=r.object_id)
    if row.state == "transfer":
        return "PP_op", PlanPath.Request(goal=_arm_and_base(s.placing), end_effector=ee, holding=r.object_id,
                                         seed=r.seed)
    if row.state == "open":
        return "open", Open.Request()
    if row.state == "detach":
        return "detach", Detach.Request(id=r.object_id)   # where the hand released it
    if row.state == "retreat":
        home = JointState(name=[f"j{i}" for i in range(1, 7)], position=list(HOME_ARM))
        return "PP_op", PlanPath.Request(goal=home, end_effector=ee, depart=RETREAT, seed=r.seed)
    raise AssertionError(row.state)


def consume(a, row, reply):
    """What a successful reply gives the next states."""
    s = a.local
    if row.state == "placements":  # thesis 2.3: placed as it was picked, when it can be
        s.target = min(reply.placements, key=lambda p: _turn(p.pose, _object_pose(a))).pose
    elif row.state == "grasps":
        s.grasps, s.k = list(reply.grasps), 0
    elif row.state == "compatibility":
        s.placing = reply.configuration
    elif row.state in ("transit", "transfer", "retreat"):
        s.path = reply.path


def _object_pose(a):
    objects = a.read("objects")
    return next(o.pose for o in objects.objects if o.id == a.req.object_id)


def _turn(p, q) -> float:
    """The rotation angle between two poses' orientations."""
    a, b = p.orientation, q.orientation
    return 2 * np.arccos(min(1.0, abs(a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w)))


def _yaw(pose) -> float:
    q = pose.orientation
    return float(np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))) if q.w or q.z else 0.0


# codels ------------------------------------------------------------------------------------------------
def start(a):
    s = a.local
    s.rows = fsm.table(fsm.PICK_AND_PLACE)
    s.pending, s.target = None, a.req.target
    s.state = "placements" if a.req.support_id else "grasps"
    s.since = time.monotonic()
    return "world"


def world(a):
    """Wait (briefly) until ObjMod's world has the object."""
    objects = a.read("objects")
    ids = [o.id for o in objects.objects] if objects else []
    if a.req.object_id not in ids:
        if time.monotonic() - a.local.since < WORLD_WAIT:
            return Pause("world")
        raise GenomError("imap::unknown_object", f"no object {a.req.object_id!r} on /objmod/objects ({ids})")
    s = a.local
    a.ids.state = ImapState(task="pick_and_place", state=s.state, calls=[])
    a.write("state", a.ids.state)
    return "step"


def step(a):
    """One state of the machine: send its request, wait for the reply, follow its flag."""
    s = a.local
    if s.state == "done":
        return _finish(a)
    if s.state.startswith("!"):
        name = s.state[1:]
        last = a.ids.state.calls[-1] if a.ids.state.calls else None
        _finish(a)
        raise GenomError(name, f"{last.name} {last.request} failed: {last.exception}: {last.detail}" if last else "")
    row = s.rows[s.state]
    if row.state == "next_grasp":
        s.k += 1
        flag = s.k < len(s.grasps)
        _record(a, row, flag, 0.0, "" if flag else "imap::needs_regrasp",
                f"grasp {s.k + 1} of {len(s.grasps)}" if flag else
                f"none of the {len(s.grasps)} grasps is compatible with the target and reachable by a path")
        return _follow(a, row, flag)
    if s.pending is None:
        client, req = request(a, row)
        s.pending, s.sent = a.call(client, req), time.monotonic()
        return Pause("step")
    if not s.pending.done():
        return Pause("step")
    reply, s.pending = s.pending.result(), None
    _record(a, row, reply.success, time.monotonic() - s.sent, reply.exception, reply.detail)
    if reply.success:
        consume(a, row, reply)
    return _follow(a, row, reply.success)


def _follow(a, row, flag):
    a.local.state = row.on_true if flag else row.on_false
    a.ids.state.state = a.local.state
    a.write("state", a.ids.state)
    return "step"


def _record(a, row, flag, seconds, exception, detail):
    a.ids.state.calls.append(OperatorCall(state=row.state, name=row.operator, request=row.request, flag=bool(flag),
                                          seconds=float(seconds), exception=exception, detail=detail[:500]))
    a.rep.calls = list(a.ids.state.calls)


def _finish(a):
    a.rep.final_pose = _object_pose(a)
    a.rep.target_pose = a.local.target
    a.rep.calls = list(a.ids.state.calls)
    a.ids.state.state = "done" if a.local.state == "done" else a.local.state.lstrip("!")
    a.write("state", a.ids.state)
    return ETHER


def stop(a):
    """Aborted: stop the robot (qarm decelerates within its limits), then end."""
    s = a.local
    if not hasattr(s, "stopping"):
        s.stopping = a.call("stop", Stop.Request())
        a.ids.state.state = "aborted"
        a.write("state", a.ids.state)
    return ETHER if s.stopping.done() else Pause("stop")


component = Component(
    name="imap",
    parameters={"gp": "gp", "xarm": "xarm", "fingm": "fingm", "objmod": "objmod", "qarm": "qarm"},
    init=init,
    inputs=[Input("objects", "/{objmod}/objects", Objects), Input("robot", "/{qarm}/state", JointState)],
    clients=CLIENTS,
    posters=[Poster("state", ImapState)],
    tasks=[Task("supervisor", period=0.01)],
    services=[
        Activity("pick_and_place", PickAndPlace, task="supervisor", validate=check,
                 throws=["unknown_object", "no_placement", "no_grasp", "needs_regrasp", "no_path",
                         "execution_failed", "grasp_failed", "world_model"],
                 codels={"start": start, "world": world, "step": step, "stop": stop}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
