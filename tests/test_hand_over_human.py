"""Robot 1 hands the soup can to the human (thesis 2.4, 3.7.1) across the processes of
graphs/handover.yaml, the test playing the human: the robot presents the can inside the human's
reach in front of its body and holds it until the human takes it (/human/take), then lets go;
ObjMod ends with the can in the human's hand where it was presented."""
from __future__ import annotations

import math
import os
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped

from genom import convert
from helpers import Graph
from imap_core.poses import quaternion_angle
from imap_robots import human_hand as H
from imap_robots.human import FRONT, Human
from imap_robots.start import human_start

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pytestmark = pytest.mark.timeout(2400)   # a graph of 10 processes and a whole task on a loaded machine
UP_WAIT = 300.0
TASK_WAIT = 1500.0   # s until the robot presents the can (planning and two motions, 2 loaded cores)


def _calls(reply) -> str:
    return "\n".join([f"{reply.exception}: {reply.detail}"] + [f"{c.state} {c.flag} {c.exception} {c.detail}"
                                                              for c in reply.calls])


def _can(objects):
    return next(o for o in objects.objects if o.id == "soup_can")


def test_robot_1_hands_the_soup_can_to_the_human_who_takes_it(client):
    from imap_interfaces.msg import GenomState, ImapState, Objects
    from imap_interfaces.srv import Close, HandOver, SetObjectPose

    with Graph(os.path.join(ROOT, "graphs", "handover.yaml"), "--timeout", str(UP_WAIT), "-p", "qarm.time_scale:=4.0",
               "-p", "qarm2.time_scale:=4.0", timeout=UP_WAIT):
        stand = client.latest(PoseStamped, "/human/pose", timeout=UP_WAIT).pose
        human = Human((stand.position.x, stand.position.y, 2 * math.atan2(stand.orientation.z, stand.orientation.w)))
        assert np.allclose(human.pose, human_start(os.path.join(ROOT, "scenes", "handover.yaml")), atol=1e-3)
        # bad input, and nothing offered yet: refused, nothing changes
        early = client.call(Close, "/human/take", object_id="soup_can")
        assert not early.success and early.exception == "human::nothing_offered"
        bad = client.call(SetObjectPose, "/human/receive", id="")
        assert not bad.success and bad.exception == "genom::bad_input"
        kept = client.call(HandOver, "/imap/hand_over", object_id="soup_can", receiver="human", support_id="kitchen_table")
        assert not kept.success and kept.exception == "genom::bad_input"

        future = client.call_async(HandOver, "/imap/hand_over", object_id="soup_can", giver="qarm", receiver="human",
                                   seed=1)
        # the robot presents it and waits: the human module runs `receive`
        client.latest(GenomState, "/human/genom_state", timeout=TASK_WAIT,
                      where=lambda m: any(a.request == "receive" for a in m.activities) or future.done())
        assert not future.done(), _calls(future.result())
        offered = time.monotonic()
        can = _can(client.latest(Objects, "/objmod/poses", where=lambda m: bool(_can(m).held_by)))
        assert list(can.held_by) == ["qarm"]                       # the robot alone holds it until the take
        com = [can.center_of_mass.x, can.center_of_mass.y, can.center_of_mass.z, 1.0]
        centre = (convert.pose_matrix(can.pose) @ com)[:3]
        assert (centre - human.world[:3, 3]) @ human.forward >= FRONT   # presented in front of the body
        state = client.latest(ImapState, "/imap/state")
        assert state.task == "hand_over" and state.state == "h_receive"
        assert [c.state for c in state.calls if c.state == "g_open"] == []   # the robot's hand still closed

        took = time.monotonic()
        take = client.call(Close, "/human/take", object_id="soup_can")   # the human takes it
        assert take.success, take.detail
        reply = client.wait(future, 600)
        assert reply.success, _calls(reply)
        assert not reply.fallback and reply.held_by == "human"

        # the robot's hand opened only after the take: the human's receive lasted until it
        states = [c.state for c in reply.calls]
        assert states.index("h_receive") < states.index("h_attach") < states.index("g_open") < states.index("g_detach")
        receive = reply.calls[states.index("h_receive")]
        assert receive.flag and receive.seconds >= took - offered
        double = reply.calls[states.index("double_grasp")]
        assert double.flag and double.name == "IGP_op"

        # the hand took it inside its reach shell, the palm in front of the body, the can in its fingers
        hand = convert.pose_matrix(client.latest(PoseStamped, "/human/hand").pose)
        assert human.reachable(hand)[0]
        final = _can(client.latest(Objects, "/objmod/poses", where=lambda m: list(_can(m).held_by) == ["human"]))
        in_hand = np.linalg.inv(hand) @ convert.pose_matrix(final.pose) @ com
        assert abs(in_hand[0]) < H.OPENING / 2 and -H.AHEAD < in_hand[2] < 0.1, in_hand   # between thumb and fingers
        # ObjMod: in the human's hand where it was presented (1 cm, 5 degrees)
        d = np.linalg.norm(convert.pose_matrix(reply.final_pose)[:3, 3] - convert.pose_matrix(reply.target_pose)[:3, 3])
        angle = quaternion_angle(convert.quaternion(reply.final_pose), convert.quaternion(reply.target_pose))
        assert d <= 0.01 and angle <= math.radians(5), (d, angle)
        assert np.allclose(convert.pose_matrix(final.pose), convert.pose_matrix(reply.final_pose), atol=1e-3)


def test_the_committed_run_shows_the_offer_the_take_and_the_robot_letting_go_after_it():
    """bags/hand_over_human.mcap (`imap demo --task hand_over --receiver human`, its human taking
    after take_after): the human's receive replied before the robot's fingers opened; the hand moved
    from its rest to the grasp; the can held by qarm, then both, then the human alone."""
    from imap_cli import bagfile

    topics = ("/human/receive/_service_event", "/fingm/open/_service_event", "/objmod/poses", "/human/hand")
    seen = {t: [] for t in topics}
    for topic, t, msg in bagfile.read(os.path.join(ROOT, "bags", "hand_over_human.mcap"), topics):
        seen[topic].append((t, msg))
    replied = [t for t, e in seen["/human/receive/_service_event"] if e.info.event_type == 2 and e.response[0].success]
    opened = [t for t, e in seen["/fingm/open/_service_event"] if e.info.event_type == 1]
    assert len(replied) == 1 and opened and replied[0] < min(opened)
    hands = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for _, m in seen["/human/hand"]])
    assert len(hands) > 2 and np.linalg.norm(hands[-1] - hands[0]) > 0.2
    holds = [tuple(o.held_by) for _, m in seen["/objmod/poses"] for o in m.objects if o.id == "soup_can"]
    assert holds.index(("qarm",)) < holds.index(("qarm", "human")) < holds.index(("human",)) and holds[-1] == ("human",)
