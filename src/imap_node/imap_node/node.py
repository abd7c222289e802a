"""IMAP: the supervisor (thesis chapter 2, Fig. 2.3) as a GenoM module.

`imap list --gen imap` prints its declaration (the GenoM .gen text, rendered from `component`).

The machine is the table `pick_and_place.PICK_AND_PLACE` (rows of stages, run by `stages.run`):
each state sends its operator's request, built from the task's data, waits for the reply within a
deadline while watching that the modules it needs are alive (`watch`), and moves on the reply's
flag. Every call is written to the poster /imap/state. Aborting the activity stops the robot (qarm
stop) and, if the object is held, puts it back; so does a failure after the attach.
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from genom import ETHER, Activity, BadInput, Client, Component, GenomError, Input, Pause, Poster, Task
from imap_interfaces.msg import GenomState, ImapState, Objects
from imap_interfaces.srv import (AbortActivity, Attach, CheckCompatibility, Close, Detach, ExchangeConfigurations,
                                 HandOver, Open, PickAndPlace, PlanDoubleGrasp, PlanGraspSet, PlanPath, Regrasp,
                                 SetObjectPose, StablePlacements, Stop, TrackPath)

from . import hand_over as ho, stages
from .pick_and_place import PICK_AND_PLACE, Task as TaskData
from .watch import MODULES, Watch

WORLD_WAIT = 5.0       # s to wait for ObjMod's world to hold the object

CLIENTS = [Client("SG_op", PlanGraspSet, "/{gp}/plan_grasp_set"),
           Client("SP_op", StablePlacements, "/{gp}/stable_placements"),
           Client("CT_op", CheckCompatibility, "/{gp}/check_compatibility"),
           Client("PP_op", PlanPath, "/{gp}/plan_path"), Client("RG_op", Regrasp, "/{gp}/regrasp"),
           Client("xarm", TrackPath, "/{xarm}/track_path"),
           Client("close", Close, "/{fingm}/close"), Client("open", Open, "/{fingm}/open"),
           Client("attach", Attach, "/{objmod}/attach"), Client("detach", Detach, "/{objmod}/detach"),
           Client("stop", Stop, "/{qarm}/stop"),
           # the hand-over (hand_over.py): IGP_op, EC_op, and robot 2's own modules
           Client("IGP_op", PlanDoubleGrasp, "/{gp}/plan_double_grasp"),
           Client("EC_op", ExchangeConfigurations, "/{gp}/exchange_configurations"),
           Client("xarm2", TrackPath, "/{xarm2}/track_path"), Client("close2", Close, "/{fingm2}/close"),
           Client("open2", Open, "/{fingm2}/open"), Client("stop2", Stop, "/{qarm2}/stop"),
           Client("receive", SetObjectPose, "/{human}/receive")] \
    + [Client(f"abort_{m}", AbortActivity, f"/{{{m}}}/abort_activity") for m in MODULES]   # calls given up


PUT_BACK_TIMEOUT = 300.0  # s an aborted task may take to stop: it puts a held object down first (SP_op,
                          # CT_op, PP_op, the carry, open, detach: issue 12's recovery), not 10 s

def init(m):
    return SimpleNamespace(state=ImapState(), heard={})   # heard: the modules' processes across tasks (Watch)


def _movable(c, object_id: str) -> None:
    """Fixed furniture (a table, a shelf) is never picked nor handed over: refused before any work."""
    world = c.read("objects")
    fixed = next((o for o in getattr(world, "objects", []) if o.id == object_id and o.fixed), None)
    if fixed is not None:
        raise BadInput(f"{object_id} is fixed furniture{' (a support)' if fixed.support else ''}: it is not moved")


def check(c):
    r = c.req
    if not r.object_id:
        raise BadInput("no object_id")
    _movable(c, r.object_id)
    if r.end_effector not in ("", "gripper3", "barrett"):
        raise BadInput(f"unknown end effector {r.end_effector!r}")
    q = r.target.orientation
    if not r.support_id and abs(np.linalg.norm([q.x, q.y, q.z, q.w]) - 1.0) > 1e-3:
        raise BadInput("target orientation is not a unit quaternion")


def start(a):
    s, r = a.local, a.req
    s.rows, s.call = stages.table(PICK_AND_PLACE), None
    s.watch = Watch({c.name: c.service.split("/")[1].strip("{}") for c in CLIENTS},
                    {m: getattr(a.params, m) for m in MODULES}, a.ids.heard)
    s.state, s.task = ("placements" if r.support_id else "grasps"), "pick_and_place"
    s.t = TaskData(object_id=r.object_id, end_effector=r.end_effector or "gripper3", seed=r.seed,
               support_id=r.support_id, target=r.target, start=r.target)
    return "world"


def check_hand_over(c):
    r = c.req
    if not r.object_id:
        raise BadInput("no object_id")
    _movable(c, r.object_id)
    giver, receiver = r.giver or ho.ROBOTS[0], r.receiver or ho.ROBOTS[1]
    if giver not in ho.ROBOTS or receiver not in ho.ROBOTS + (ho.HUMAN,) or giver == receiver:
        raise BadInput(f"giver {giver!r}, receiver {receiver!r}: two of {', '.join(ho.ROBOTS)} (or the "
                       f"receiver {ho.HUMAN})")
    p, q = r.target.position, r.target.orientation
    if receiver == ho.HUMAN and (p.x or p.y or p.z or r.support_id):
        raise BadInput("the human keeps what it is given: no target or support_id")
    if receiver == ho.HUMAN and c.read("human_pose") is None:
        raise GenomError("imap::module_lost", f"nothing heard on /{c.params.human}/pose (is the human module up?)")
    if (p.x or p.y or p.z) and not r.support_id and abs(np.linalg.norm([q.x, q.y, q.z, q.w]) - 1.0) > 1e-3:
        raise BadInput("target orientation is not a unit quaternion")


def start_hand_over(a):
    s, r = a.local, a.req
    giver, receiver = r.giver or ho.ROBOTS[0], r.receiver or ho.ROBOTS[1]
    s.rows, s.call = stages.table(ho.rows(giver, receiver)), None
    s.watch = Watch({c.name: c.service.split("/")[1].strip("{}") for c in CLIENTS},
                    {m: getattr(a.params, m) for m in MODULES}, a.ids.heard)
    s.state, s.task = "double_grasp", "hand_over"
    p = r.target.position
    s.t = ho.HandTask(object_id=r.object_id, end_effector="gripper3", seed=r.seed, support_id=r.support_id,
                      target=r.target, start=r.target, giver=giver, receiver=receiver,
                      carry=bool(r.support_id or p.x or p.y or p.z))
    return "world"


def step_hand_over(a):
    """One period of the hand-over's machine; the reply says whether it fell back, who holds the object."""
    t, state = a.local.t, a.read("robot2" if a.local.t.receiver == ho.ROBOTS[1] else "robot")
    if state is not None and "base_x" in state.name:
        t.receiver_xy = (state.position[state.name.index("base_x")], state.position[state.name.index("base_y")])
    human = a.read("human_pose")
    if t.receiver == ho.HUMAN and human is not None:
        t.human_pose, t.receiver_xy = human.pose, (human.pose.position.x, human.pose.position.y)
    out = step(a)
    a.rep.fallback = t.fallback
    if t.world and any(o.id == t.object_id for o in t.world.objects):
        a.rep.held_by = ", ".join(t.holders())
    return out


def world(a):
    """Wait (briefly) until ObjMod's world has the object."""
    def unknown(objects):
        ids = [o.id for o in objects.objects] if objects else []
        raise GenomError("imap::unknown_object", f"no object {a.req.object_id!r} on /objmod/objects ({ids})")
    s = a.local
    objects = a.wait_poster("objects", lambda m: a.req.object_id in {o.id for o in m.objects}, WORLD_WAIT,
                            on_timeout=unknown)
    if isinstance(objects, Pause):
        return objects
    s.t.world = objects
    s.t.start, s.begun = s.t.obj().pose, True
    a.ids.state = ImapState(task=s.task, state=s.state, calls=[])
    a.write("state", a.ids.state)
    return "step"


def step(a):
    """One period of the machine (stages.run): the rows of PICK_AND_PLACE hold the task's behaviour."""
    a.local.t.world = a.read("objects")
    return stages.run(a, a.local, a.local.watch)


def stop(a):
    """Aborted: drop the pending call and stop the robot (halt); holding the object, put it back."""
    s = a.local
    if not getattr(s, "begun", False):   # before the machine began: nothing moved
        return ETHER
    if stages.is_terminal(s.state):
        return "step"
    if s.call is not None:
        s.watch.abandon(a, s.call)
        s.call = None
    s.t.failure = s.t.failure or ("genom::interrupted", f"aborted in {s.state}")
    stages.goto(a, s, "halt_held" if s.t.held else "halt")   # ObjMod's replies: its poster may lag
    return "step"


component = Component(
    name="imap",
    parameters={"gp": "gp", "xarm": "xarm", "fingm": "fingm", "objmod": "objmod", "qarm": "qarm",
                "xarm2": "xarm2", "fingm2": "fingm2", "qarm2": "qarm2",   # robot 2 (hand-over)
                "human": "human"},                                        # the human receiver
    init=init,
    inputs=[Input("objects", "/{objmod}/poses", Objects, at_start=True),
            Input("robot", "/{qarm}/state", JointState, at_start=True),
            Input("trajectory", "/{xarm}/trajectory", JointTrajectory),
            Input("robot2", "/{qarm2}/state", JointState, at_start=True),
            Input("trajectory2", "/{xarm2}/trajectory", JointTrajectory),
            Input("human_pose", "/{human}/pose", PoseStamped, at_start=True)]
    + [Input(f"life_{m}", f"/{{{m}}}/genom_state", GenomState) for m in MODULES],   # signs of life
    clients=CLIENTS,
    posters=[Poster("state", ImapState)],
    tasks=[Task("supervisor", period=0.01)],
    services=[
        Activity("pick_and_place", PickAndPlace, task="supervisor", validate=check, stop_timeout=PUT_BACK_TIMEOUT,
                 throws=["unknown_object", "no_placement", "no_grasp", "needs_regrasp", "no_regrasp", "no_path",
                         "execution_failed", "grasp_failed", "world_model", "module_lost", "timeout"],
                 codels={"start": start, "world": world, "step": step, "stop": stop}),
        Activity("hand_over", HandOver, task="supervisor", validate=check_hand_over, interrupts=["pick_and_place"],
                 throws=["unknown_object", "no_double_grasp", "no_placement", "no_grasp", "needs_regrasp", "no_regrasp",
                         "no_path", "execution_failed", "grasp_failed", "world_model", "module_lost", "timeout",
                         "not_taken"],
                 codels={"start": start_hand_over, "world": world, "step": step_hand_over, "stop": stop}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
