"""The hand-over machine (thesis 2.4, Fig. 2.6) as a table of stages, and the task's data.

IGP_op gives two grasps on the object; CT_op the giver's whole configuration picking it where it rests
with the first (else with the second, the receiver taking the first: a grasp near the support cannot
pick it; neither, or no exchange for the pair: IGP_op's next pair, the next seed, REPLANS times); EC_op
the exchange configurations where the giver holds it with its grasp and the receiver with the other
(both robots placed, both arms closed on the object). The giver picks it and carries it to the exchange;
the receiver comes, closes its hand and is attached in ObjMod too (the two-hand hold); the giver opens,
is detached and retreats; the receiver carries it to its target, if the request gives one. The rows of
each robot call its own modules (robot 1: qarm, xarm, fingm; robot 2: qarm2, xarm2, fingm2), the gP and
ObjMod requests name it (`robot`).

To the human (receiver `human`, thesis 3.7.1): IGP_op's second grasp is the human hand's, EC_op puts
it inside the human's reach in front of its body; the giver carries the object there and holds it
until the human takes it (human_node's /human/receive ends after the human's /human/take); the human
is attached in ObjMod (its hand poster leads the object once the giver lets go), the giver opens, is
detached and retreats. The human keeps it.

Without a double grasp (the object too small or too big for two hands) or an exchange, the fallback
of 2.2: the giver places the object by pick-and-place (pick_and_place.PICK_AND_PLACE's rows) on the
support nearest the receiver; the reply says so (`fallback`). A module lost or late, or an abort,
stops both robots (`halt`, `halt_held`); the failure says who holds the object.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

import numpy as np
from geometry_msgs.msg import Point, Pose
from sensor_msgs.msg import JointState

from imap_interfaces.msg import Grasp
from imap_interfaces.srv import (Attach, CheckCompatibility, Close, Detach, ExchangeConfigurations, Open,
                                 PlanDoubleGrasp, SetObjectPose, StablePlacements, Stop)

from .pick_and_place import (APPROACH, CHECK, GRASP_BUDGET, HALT, HAND, INTENSITY, PATH_BUDGET, PICK_AND_PLACE,
                             TIMING, WORLD, Task, _arm_and_base, _fixed, _home, _next_spot, _path, _plan,
                             _planned, _track, _turn, _yaw)
from .stages import Row

HUMAN, HUMAN_HAND = "human", "human_hand"   # the human receiver (human_node) and its hand (thesis 3.7.1)
HUMAN_RADIUS = 2.0          # m the giver's base may move for an exchange with the human (who stays where it is)
HUMAN_GRASP_BUDGET = 150.0  # s of IGP_op to the human (both hands planned free of the object's surroundings)
REPLANS = 2                 # IGP_op's pairs tried again when neither grasp (to the human: the giver's) picks it
HUMAN_WAIT = 330.0          # s the human may take to take the object (human_node's patience, 300 s, and a margin)
EXCHANGE_BUDGET = 30.0     # s of EC_op (it samples four rounds of 1024 object poses at most)
ROBOTS = ("qarm", "qarm2")  # robot k's instances: qarm, xarm, fingm, then <module>k (README "Two robots")


def suffix(instance: str) -> str:
    """The suffix of a robot's module instances: '' for qarm (xarm, fingm), '2' for qarm2 (xarm2...)."""
    return instance[len("qarm"):]


@dataclass
class HandTask(Task):
    """A hand-over's data (the fallback's pick-and-place rows run on it as on their own Task)."""

    giver: str = "qarm"
    receiver: str = "qarm2"
    carry: bool = False                # the receiver puts it at `target` (or on `support_id`) afterwards
    first: Grasp | None = None         # IGP_op: the giver's grasp, planned where the object rests
    second: Grasp | None = None        # IGP_op: the receiver's
    exchanges: list = field(default_factory=list)   # EC_op's configurations, best first
    e: int = 0                         # the exchange configuration tried
    pick: JointState | None = None     # CT_op: the giver holding the object where it rests
    swapped: bool = False              # the giver took IGP_op's second grasp (the first did not pick it)
    fallback: bool = False             # 2.2: no double grasp or no exchange: pick-and-place instead
    human_pose: Pose | None = None     # where the human receiver stands (/human/pose)
    replans: int = 0                   # IGP_op's pairs planned again (_replan)

    def holders(self) -> list[str]:
        return list(self.obj().held_by)

    def whereabouts(self) -> str:
        held = self.holders()
        return f"{self.object_id} is held by {' and '.join(held)} (attached in ObjMod)" if held \
            else super().whereabouts()


# requests and what the replies give ------------------------------------------------------------------
def _grasps(t, reply):
    t.first, t.second = reply.first, reply.second


def _exchange(t):
    return ExchangeConfigurations.Request(object_id=t.object_id, first=t.first, second=t.second, giver=t.giver,
                                          receiver=t.receiver, seed=t.seed, human=t.human_pose or Pose(),
                                          radius=HUMAN_RADIUS if t.receiver == HUMAN else 0.0)


def _exchanges(t, reply):
    t.exchanges, t.e = list(reply.configurations), 0


def _next_exchange(t):
    t.e += 1
    if t.e < len(t.exchanges):
        return True, f"exchange configuration {t.e + 1} of {len(t.exchanges)}"
    return False, f"no path reaches any of the {len(t.exchanges)} exchange configurations"


def _giver_grasp(t):
    """CT_op with the giver's grasp and the object where it rests: the giver's pick configuration."""
    return CheckCompatibility.Request(object_id=t.object_id, grasp=t.first, target=t.start, seed=t.seed,
                                      robot=t.giver)


def _receiver_grasp(t) -> Grasp:
    """The receiver's grasp as it holds the object now: its hand at the exchange configuration."""
    g = copy.deepcopy(t.second)
    g.grasp_frame = t.exchanges[t.e].receiver_hand
    return g


def _picked(t, reply):
    """CT_op's pick configuration, and the giver's grasp as it will hold the object: the tool where CT_op
    puts it (RELEASE_HEIGHT above IGP_op's frame), so that EC_op places the object where it will be."""
    t.pick = reply.configuration
    t.first = copy.deepcopy(t.first)
    t.first.grasp_frame = reply.tool_frame


def _swap(t):
    """CT_op refused the giver's grasp where the object rests: the giver takes the other one (once)."""
    if t.swapped:
        return False, "neither grasp of the pair picks the object where it rests"
    t.swapped, t.first, t.second = True, t.second, t.first
    return True, "the giver takes IGP_op's second grasp, the receiver the first"


def _presented(t, reply):
    """The human took it: where it was presented (EC_op's object pose) is where it should stay, in its hand."""
    t.target = t.exchanges[t.e].object_pose


def _replan(t):
    """CT_op refused the pair where the object rests (to the human: the giver's grasp; the other is the
    human hand's, a robot cannot take it), or EC_op found no exchange for it: IGP_op plans another pair
    (the next seed), REPLANS times at most; then the fallback."""
    if t.replans >= REPLANS:
        return False, (f"none of IGP_op's {REPLANS + 1} pairs both picks the object where it rests (CT_op) and "
                       f"meets at an exchange configuration (EC_op)")
    t.replans, t.seed, t.swapped = t.replans + 1, t.seed + 1, False
    return True, f"IGP_op again (seed {t.seed})"


def _may_carry(t):
    t.spots, t.j, t.put_on = [t.target], 0, t.support_id or "the target"   # on a support: SP_op's (_receiver_spots)
    return (True, "the receiver puts it at its target") if t.carry else (False, "the receiver keeps it")


def _receiver_spots(t, reply):
    """SP_op's placements, the one turned least from the object's start first (placed as picked, when it can)."""
    t.spots, t.j = sorted((p.pose for p in reply.placements), key=lambda p: _turn(p, t.start)), 0


def _receiver_placing(t, reply):
    t.target, t.placing = t.spots[t.j], reply.configuration


def _on_support(t):
    return (True, f"a stable placement on {t.support_id}") if t.support_id else (False, "the target pose")


def _fallback(t):
    """2.2: place it with pick-and-place on the support nearest the receiver (robot 1 only: the
    pick-and-place rows drive qarm, xarm, fingm)."""
    if t.giver != ROBOTS[0]:
        return False, f"the pick-and-place fallback drives {ROBOTS[0]}, not {t.giver}"
    near = _receiver_xy(t)
    supports = [o for o in t.world.objects if o.support]
    if near is None or not supports:
        return False, "no support or no receiver position for the fallback"
    best = min(supports, key=lambda o: np.hypot(o.pose.position.x - near[0], o.pose.position.y - near[1]))
    t.fallback, t.support_id = True, best.id
    t.target = Pose(position=Point(x=float(best.pose.position.x), y=float(best.pose.position.y)))
    t.target.orientation.w = 1.0
    t.tried = []
    return True, f"no hand-over: pick-and-place onto {best.id}, the support nearest {t.receiver}"


def _receiver_xy(t):
    """Where the receiver stands (set by the node from its state poster, or the human's pose)."""
    return getattr(t, "receiver_xy", None)


def _let_go(p: str, who: str, k: str, after: str) -> tuple[Row, ...]:
    """The robot `who` (task field giver or receiver; modules suffixed `k`) opens its hand, is detached
    in ObjMod (the other robot, if any, keeps the object), folds its arm back (states prefixed by `p`)."""
    return (
        Row(f"{p}open", "fingm", f"/fingm{k}/open", f"{p}detach", "!imap::execution_failed", f"open{k}",
            build=lambda t: Open.Request(), deadline=_fixed(HAND)),
        Row(f"{p}detach", "ObjMod", f"/objmod/detach (the {who} lets go)", f"{p}retreat", "!imap::world_model",
            "detach", build=lambda t: Detach.Request(id=t.object_id, robot=getattr(t, who)), deadline=_fixed(WORLD)),
        Row(f"{p}retreat", "PP_op", "/gp/plan_path", f"{p}leave", "!imap::no_path", "PP_op",
            build=lambda t: _home(t, getattr(t, who)), take=_path, deadline=_planned(PATH_BUDGET)),
        Row(f"{p}leave", "xarm", f"/xarm{k}/track_path", after, "!imap::execution_failed", f"xarm{k}",
            build=_track, deadline=_fixed(TIMING)),
    )


def hand_over(giver: str = "qarm", receiver: str = "qarm2") -> tuple[Row, ...]:
    """The rows of the hand-over from `giver` (a robot instance) to `receiver` (another, or the human)."""
    g, human = suffix(giver), receiver == HUMAN
    return (
        Row("double_grasp", "IGP_op", "/gp/plan_double_grasp", "giver_grasp", "fallback", "IGP_op",
            build=lambda t: PlanDoubleGrasp.Request(object_id=t.object_id, seed=t.seed,
                                                    second_end_effector=HUMAN_HAND if human else ""),
            take=_grasps, deadline=_planned(HUMAN_GRASP_BUDGET if human else GRASP_BUDGET)),
        Row("giver_grasp", "CT_op", "/gp/check_compatibility (the giver's grasp where it rests)", "exchange",
            "swap_grasps", "CT_op", build=_giver_grasp, take=_picked, deadline=_fixed(CHECK)),
        *((Row("swap_grasps", "choose", "(another pair to the human)", "double_grasp", "fallback", build=_replan),)
          if human else
          (Row("swap_grasps", "choose", "(the giver takes the other grasp)", "giver_grasp", "another_pair",
               build=_swap),
           Row("another_pair", "choose", "(another pair: IGP_op again)", "double_grasp", "fallback",
               build=_replan))),
        Row("exchange", "EC_op", "/gp/exchange_configurations", "g_transit", "swap_grasps" if human else "another_pair",
            "EC_op", build=_exchange, take=_exchanges, deadline=_planned(EXCHANGE_BUDGET)),
        Row("g_transit", "PP_op", "/gp/plan_path", "g_approach", "!imap::no_path", "PP_op",
            build=lambda t: _plan(t, robot=t.giver, goal=t.pick, approach=APPROACH), take=_path,
            deadline=_planned(PATH_BUDGET)),
        Row("g_approach", "xarm", f"/xarm{g}/track_path", "g_close", "!imap::execution_failed", f"xarm{g}",
            build=_track, deadline=_fixed(TIMING)),
        Row("g_close", "fingm", f"/fingm{g}/close", "g_attach", "!imap::grasp_failed", f"close{g}",
            build=lambda t: Close.Request(object_id=t.object_id, intensity=INTENSITY), deadline=_fixed(HAND)),
        Row("g_attach", "ObjMod", "/objmod/attach", "g_transfer", "!imap::world_model", "attach",
            build=lambda t: Attach.Request(id=t.object_id, robot=t.giver),
            take=lambda t, rep: setattr(t, "attached", True), deadline=_fixed(WORLD)),
        Row("g_transfer", "PP_op", "/gp/plan_path (to the exchange configuration)", "g_carry", "next_exchange",
            "PP_op", build=lambda t: _plan(t, robot=t.giver, goal=_arm_and_base(t.exchanges[t.e].giver),
                                           holding=t.object_id),
            take=_path, deadline=_planned(PATH_BUDGET)),
        Row("next_exchange", "choose", "(next exchange configuration)", "g_transfer", "!imap::no_path",
            build=_next_exchange),
        Row("g_carry", "xarm", f"/xarm{g}/track_path", "h_receive" if human else "r_transit",
            "!imap::execution_failed", f"xarm{g}", build=_track, deadline=_fixed(TIMING)),
        *(to_human(g) if human else to_robot(g, suffix(receiver))),
        # 2.2: no double grasp, no exchange: pick-and-place (PICK_AND_PLACE's rows from 'placements')
        Row("fallback", "choose", "(2.2: pick-and-place onto the support nearest the receiver)", "placements",
            "!imap::no_double_grasp", build=_fallback),
        # a module lost or late, or an abort: stop both robots (holding it or not: nothing is put back)
        *(Row(state, "qarm", f"/qarm{g}/stop", f"{state}_2", f"{state}_2", f"stop{g}", build=lambda t: Stop.Request(),
              deadline=_fixed(HALT)) for state in ("halt", "halt_held")),
        *(Row(f"{state}_2", "choose", "(the human is not stopped)", "failed", "failed", build=lambda t: (True, ""))
          if human else
          Row(f"{state}_2", "qarm", f"/qarm{suffix(receiver)}/stop", "failed", "failed", f"stop{suffix(receiver)}",
              build=lambda t: Stop.Request(), deadline=_fixed(HALT)) for state in ("halt", "halt_held")),
    )


def to_robot(g: str, r: str) -> tuple[Row, ...]:
    """The receiver robot (modules suffixed `r`) comes, takes the object, the giver (`g`) lets go; the
    receiver carries it to its target, if any."""
    return (
        Row("r_transit", "PP_op", "/gp/plan_path (the receiver to the exchange)", "r_approach", "!imap::no_path",
            "PP_op", build=lambda t: _plan(t, robot=t.receiver, goal=t.exchanges[t.e].receiver, approach=APPROACH),
            take=_path, deadline=_planned(PATH_BUDGET)),
        Row("r_approach", "xarm", f"/xarm{r}/track_path", "r_close", "!imap::execution_failed", f"xarm{r}",
            build=_track, deadline=_fixed(TIMING)),
        Row("r_close", "fingm", f"/fingm{r}/close", "r_attach", "!imap::grasp_failed", f"close{r}",
            build=lambda t: Close.Request(object_id=t.object_id, intensity=INTENSITY), deadline=_fixed(HAND)),
        Row("r_attach", "ObjMod", "/objmod/attach (the two-hand hold)", "g_open", "!imap::world_model", "attach",
            build=lambda t: Attach.Request(id=t.object_id, robot=t.receiver), deadline=_fixed(WORLD)),
        *_let_go("g_", "giver", g, "may_carry"),
        Row("may_carry", "choose", "(a target for the receiver)", "on_support", "done", build=_may_carry),
        Row("on_support", "choose", "(on a support)", "r_placements", "r_compatibility", build=_on_support),
        Row("r_placements", "SP_op", "/gp/stable_placements", "r_compatibility", "!imap::no_placement", "SP_op",
            build=lambda t: StablePlacements.Request(object_id=t.object_id, support_id=t.support_id,
                                                     near=t.target.position, yaw=_yaw(t.target), max_placements=5),
            take=_receiver_spots, deadline=_fixed(CHECK)),
        Row("r_compatibility", "CT_op", "/gp/check_compatibility (the receiver's grasp at the target)", "r_transfer",
            "r_next_spot", "CT_op",
            build=lambda t: CheckCompatibility.Request(object_id=t.object_id, grasp=_receiver_grasp(t),
                                                       target=t.spots[t.j], seed=t.seed, robot=t.receiver),
            take=_receiver_placing, deadline=_fixed(CHECK)),
        Row("r_next_spot", "choose", "(next placement)", "r_compatibility", "!imap::no_placement", build=_next_spot),
        Row("r_transfer", "PP_op", "/gp/plan_path", "r_carry", "!imap::no_path", "PP_op",
            build=lambda t: _plan(t, robot=t.receiver, goal=_arm_and_base(t.placing), holding=t.object_id),
            take=_path, deadline=_planned(PATH_BUDGET)),
        Row("r_carry", "xarm", f"/xarm{r}/track_path", "r_open", "!imap::execution_failed", f"xarm{r}",
            build=_track, deadline=_fixed(TIMING)),
        *_let_go("r_", "receiver", r, "done"),
    )


def to_human(g: str) -> tuple[Row, ...]:
    """The giver holds the object at the exchange configuration (the human's hand at IGP_op's
    human_hand grasp within its reach, in front of its body) until the human takes it (human_node:
    /human/take, or its take_after), is attached to the human too, then lets go."""
    return (
        Row("h_receive", "human", "/human/receive (until the human takes it)", "h_attach", "!imap::not_taken",
            "receive", build=lambda t: SetObjectPose.Request(id=t.object_id, pose=t.exchanges[t.e].receiver_hand),
            take=_presented, deadline=_fixed(HUMAN_WAIT)),
        Row("h_attach", "ObjMod", "/objmod/attach (the human's hand and the giver's)", "g_open", "!imap::world_model",
            "attach", build=lambda t: Attach.Request(id=t.object_id, robot=HUMAN), deadline=_fixed(WORLD)),
        *_let_go("g_", "giver", g, "done"),
    )


def rows(giver: str = "qarm", receiver: str = "qarm2") -> tuple[Row, ...]:
    """The whole table: the hand-over's rows, then pick-and-place's for the fallback (the hand-over's
    halt rows replace pick-and-place's)."""
    own = hand_over(giver, receiver)
    names = {row.state for row in own}
    return own + tuple(row for row in PICK_AND_PLACE if row.state not in names)


HAND_OVER = rows()
