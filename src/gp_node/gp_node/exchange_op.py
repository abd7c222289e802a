"""EC_op, the exchange configurations of a hand-over (thesis 2.4.1, Alg. 4-6, Fig. 2.8), as gP's
request /gp/exchange_configurations: a thin adapter from the request to gp_node.exchange.

The giver is a robot instance, the receiver another one or `human` (imap_robots.Human at the
request's pose, its grasp IGP_op's human_hand one: the hand's fingers at it are checked too). The
grasps are IGP_op's pair, planned where the object is now (world frames; their `configuration`
holds the finger joints at the grasp). The world's other objects, and a robot neither giving nor
receiving where it stands, are the obstacles; each robot is checked against the other by the
sampler itself. The valid configurations are kept
per scene (an ExchangeRoadmap in gP's internal data) for the next request.
"""
from __future__ import annotations

import numpy as np

from genom import ETHER, BadInput, GenomError, convert
from imap_interfaces.msg import ExchangeConfiguration, ExchangeCounts
from imap_robots import Human, load
from imap_robots.human_hand import HumanHand

from . import inputs, robots
from .checks import joint_state, pose
from .exchange import ExchangeRoadmap, Side, exchange_configurations as sample

HUMAN, HUMAN_HAND = "human", "human_hand"
RADIUS, KEEP = 1.0, 10


def check(c):
    r = c.req
    if not r.object_id:
        raise BadInput("no object_id")
    if r.receiver != HUMAN:
        robots.named(c, r.receiver or c.params.qarm2)
    if (r.giver or c.params.qarm) == (r.receiver or c.params.qarm2):
        raise BadInput(f"the giver and the receiver are both {r.giver or c.params.qarm}")
    if r.giver == HUMAN:
        raise BadInput("the giver must be a robot")
    robots.named(c, r.giver)
    if not (0.0 <= r.radius <= 5.0):
        raise BadInput(f"radius {r.radius} not in [0, 5] m (0: {RADIUS})")
    for which in ("first", "second"):
        g = getattr(r, which)
        hands = ("", "gripper3", "barrett") + ((HUMAN_HAND,) if which == "second" and r.receiver == HUMAN else ())
        if g.end_effector not in hands:
            raise BadInput(f"{which}: unknown end effector {g.end_effector!r} (one of {', '.join(hands[1:])})")
        if g.end_effector != HUMAN_HAND:
            joint_state(g.configuration, g.end_effector, f"{which}.configuration")
        pose(g.grasp_frame, f"{which}.grasp_frame")
    pose(r.human, "human")


def _side(a, instance, grasp, object_pose) -> Side:
    """A robot's chain: its model, its grasp in the object frame, its base where it stands now."""
    robot = load(grasp.end_effector or "gripper3")
    state = robots.state(a, instance)
    if state is None:
        raise GenomError("gp::no_robot_state", f"nothing received on /{instance}/state yet")
    q = convert.configuration(robot, state)
    fingers = None
    if grasp.configuration.name:
        fingers = convert.configuration(robot, grasp.configuration)[robot.finger_idx]
    in_object = np.linalg.inv(object_pose) @ convert.pose_matrix(grasp.grasp_frame)
    return Side(robot, in_object, q[robot.base_idx], fingers)


def _configuration_msg(giver: Side, receiver: Side, c) -> ExchangeConfiguration:
    msg = ExchangeConfiguration(object_pose=convert.pose_msg(c.object_pose),
                                giver=convert.joint_state(giver.agent, c.giver),
                                receiver_hand=convert.pose_msg(c.receiver_hand), cost=float(c.cost))
    if c.receiver is not None:
        msg.receiver = convert.joint_state(receiver.agent, c.receiver)
    msg.travel = [float(x) for x in c.travel]
    msg.manipulability = [float(x) for x in c.manipulability]
    return msg


def _counts_msg(k) -> ExchangeCounts:
    return ExchangeCounts(**{f: getattr(k, f) for f in ExchangeCounts.get_fields_and_field_types()})


def exchange_configurations(a):
    r = a.req
    objs = inputs.objects(a)
    if r.object_id not in objs:
        raise GenomError("gp::unknown_object", f"no object {r.object_id!r} on /objmod/objects (known: {sorted(objs)})")
    held = objs.pop(r.object_id)
    model, _ = a.ids.world.model(held)
    giver = _side(a, r.giver or a.params.qarm, r.first, held.pose)
    if r.receiver == HUMAN:
        p = r.human
        receiver = Side(Human((p.position.x, p.position.y, _yaw(p))), np.linalg.inv(held.pose)
                        @ convert.pose_matrix(r.second.grasp_frame), fingers=_hand_values(r.second))
    else:
        receiver = _side(a, r.receiver or a.params.qarm2, r.second, held.pose)
    roadmap = a.ids.__dict__.setdefault("exchanges", ExchangeRoadmap())
    obstacles = [o.obstacle() for o in objs.values()] + _bystanders(a)
    ex = sample(model.mesh, giver, receiver, obstacles, radius=r.radius or RADIUS,
                keep=r.keep or KEEP, seed=r.seed, roadmap=roadmap)
    a.rep.counts = _counts_msg(ex.counts)
    if not ex.configurations:
        raise GenomError("gp::no_exchange", ex.counts.summary())
    a.rep.configurations = [_configuration_msg(giver, receiver, c) for c in ex.configurations]
    a.rep.detail = ex.counts.summary()
    return ETHER


def _bystanders(a) -> list:
    """The robots neither giving nor receiving, and the human's body (/human/pose) but when it
    receives, where they stand, as obstacles (the receiver is the sampler's own business)."""
    r = a.req
    mine = (r.giver or a.params.qarm, r.receiver or a.params.qarm2)
    return [o.obstacle() for k, o in robots.others(a, r.giver).items() if k.split(":")[0] not in mine]


def _hand_values(grasp):
    """The human hand's values at its grasp (IGP_op's human_hand configuration), None if not given."""
    c = grasp.configuration
    if grasp.end_effector != HUMAN_HAND or list(c.name) != list(HumanHand.finger_names):
        return None
    return np.asarray(c.position, float)


def _yaw(pose) -> float:
    q = pose.orientation
    return float(np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)))
