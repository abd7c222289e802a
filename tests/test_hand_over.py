"""The hand-over of thesis 2.4 (Fig. 2.6) end to end across every module of graphs/handover.yaml
(two robots: qarm/xarm/fingm and qarm2/xarm2/fingm2): the demo run and its bag (both robots'
states, both attaches, the giver's detach after the receiver's attach, the final pose), and the
fallback of 2.2 on an object no two hands can hold."""
from __future__ import annotations

import json
import math
import os
import subprocess

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message

from helpers import Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pytestmark = pytest.mark.timeout(1200)   # graphs of 4 to 9 processes and whole tasks on a loaded machine
UP_WAIT = 300.0


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("hand_over")
    bag, summary = str(out / "run.mcap"), str(out / "summary.json")
    run = subprocess.run(["imap", "demo", "--task", "hand_over", "--bag", bag, "--json", summary,
                          "--log", str(out / "demo.log"), "--seed", "1"], cwd=ROOT, capture_output=True, text=True,
                         timeout=1100)
    return run, bag, json.load(open(summary)) if os.path.exists(summary) else None


def test_robot_1_hands_the_soup_can_to_robot_2_which_puts_it_on_the_kitchen_table(demo):
    run, _, summary = demo
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert summary["success"] and summary["ok"] and summary["handed"] and not summary["fallback"]
    assert summary["distance"] <= 0.01 and summary["angle"] <= math.radians(5)
    names = {c["name"] for c in summary["calls"]}
    assert {"IGP_op", "EC_op", "CT_op", "PP_op", "xarm", "fingm", "ObjMod"} <= names


def _bag(path):
    from imap_interfaces.srv import Attach, Detach

    decoders, seen = DecoderFactory(), {"/qarm/state": [], "/qarm2/state": [], "/objmod/objects": [], "events": [],
                                         "holds": []}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            t = channel.topic
            if t in ("/objmod/attach/_service_event", "/objmod/detach/_service_event"):
                ev = deserialize_message(message.data, Attach.Event if "attach" in t else Detach.Event)
                seen["events"].append((message.log_time, t.split("/")[2], ev))
            elif t in ("/qarm/state", "/qarm2/state", "/objmod/objects"):
                seen[t].append(decoders.decoder_for("cdr", schema)(message.data))
            if t in ("/objmod/poses", "/objmod/objects"):   # who holds the can, in log-time order
                m = decoders.decoder_for("cdr", schema)(message.data)
                seen["holds"] += [tuple(o.held_by) for o in m.objects if o.id == "soup_can"]
    return seen


def test_the_bag_shows_both_robots_moving_the_two_hand_hold_and_the_giver_letting_go_last(demo):
    _, bag, summary = demo
    seen = _bag(bag)
    for robot in ("/qarm/state", "/qarm2/state"):
        q = np.array([m.position for m in seen[robot]])
        assert len(q) > 10 and np.abs(q - q[0]).max() > 0.1, robot     # each robot moved
    # requests (a service event with a request) and successful replies, in time order
    calls = [(kind, ev.request[0].robot) for _, kind, ev in sorted(seen["events"], key=lambda e: e[0]) if ev.request]
    replies = [(kind, ev.response[0].success) for _, kind, ev in sorted(seen["events"], key=lambda e: e[0])
               if ev.response]
    assert calls[:3] == [("attach", "qarm"), ("attach", "qarm2"), ("detach", "qarm")], calls
    assert all(ok for _, ok in replies), replies
    # the two-hand hold on ObjMod's posters: the light /objmod/poses (a latched poster keeps only its
    # latest value: the whole /objmod/objects of a kitchen, megabytes of meshes, may be replaced by the
    # detach's before the recorder has it)
    holds = seen["holds"]
    assert ("qarm", "qarm2") in holds and ("qarm2",) in holds
    assert holds.index(("qarm2",)) > holds.index(("qarm", "qarm2")) > holds.index(("qarm",))
    can = next(o for o in seen["/objmod/objects"][-1].objects if o.id == "soup_can")
    assert not can.held_by and 1.55 < can.pose.position.y < 2.45 and abs(can.pose.position.x) < 0.45
    assert 0.72 < can.pose.position.z < 0.85   # resting on the kitchen table's top (0.72 m)


def test_an_object_no_two_hands_can_hold_falls_back_to_pick_and_place_near_the_receiver(client):
    from geometry_msgs.msg import Pose
    from imap_interfaces.srv import HandOver, LoadObject

    with Graph(os.path.join(ROOT, "graphs", "handover.yaml"), "--timeout", str(UP_WAIT), "-p", "qarm.time_scale:=4.0",
               "-p", "qarm2.time_scale:=4.0", timeout=UP_WAIT):
        pose = Pose()
        # a 1.5 x 1.5 x 7 cm stick standing: one gripper holds it, two cannot (IGP_op: no pair of its halves
        # with the hands apart; a 5 cm cube they can, from two sides, since the gripper's contacts are its model's)
        pose.position.x, pose.position.y, pose.position.z, pose.orientation.w = 1.15, 0.2, 0.755, 1.0
        loaded = client.call(LoadObject, "/objmod/load_object", id="stick", source="box:0.015,0.015,0.07", pose=pose)
        assert loaded.success, loaded.detail
        reply = client.call(HandOver, "/imap/hand_over", timeout=300, object_id="stick", giver="qarm",
                            receiver="qarm2", seed=1)
        assert reply.success and reply.fallback, (reply.exception, reply.detail, "\n".join(
            f"{c.state} {c.flag} {c.seconds:.2f} {c.exception} {c.detail}" for c in reply.calls))
        # no two-hand hold: IGP_op finds no pair with the hands apart (or, for an object two hands fit on
        # free-hand, neither grasp of its pairs, REPLANS + 1 of them, can pick it where it rests)
        states = [c.state for c in reply.calls]
        i = states.index("fallback")
        assert states[0] == "double_grasp" and states[i + 1] == "placements", states
        assert set(states[:i]) <= {"double_grasp", "giver_grasp", "swap_grasps", "another_pair"}, states
        before = reply.calls[i - 1]
        assert (before.state == "double_grasp" and "no_double_grasp" in before.exception) or \
            (before.state == "another_pair" and not before.flag), states
        assert "kitchen_table" in reply.calls[i].detail          # the support nearest robot 2
        p = reply.final_pose.position
        assert 1.55 < p.y < 2.45 and abs(p.x) < 0.45 and not reply.held_by
        bad = client.call(HandOver, "/imap/hand_over", timeout=30, object_id="stick", giver="qarm", receiver="qarm")
        assert not bad.success and bad.exception == "genom::bad_input"


def test_an_abort_during_the_exchange_stops_both_robots_and_says_who_holds_the_object(client):
    """Abort while the receiver comes for the object the giver holds at the exchange configuration
    (Fig. 2.6): the reply is genom::interrupted, both robots are halted (both stop rows called) and
    come to rest short of the receiver's path end, and ObjMod still has the giver holding the can."""
    import time

    from imap_interfaces.msg import GenomState, ImapState, Objects
    from imap_interfaces.srv import AbortActivity, HandOver
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from helpers import LATCHED

    # the receiver at half the real pace, so that its approach outlasts a loaded machine's abort; the giver fast
    with Graph(os.path.join(ROOT, "graphs", "handover.yaml"), "--timeout", str(UP_WAIT), "-p", "qarm.time_scale:=4.0",
               "-p", "qarm2.time_scale:=0.5", timeout=UP_WAIT):
        states = []
        with client.lock:
            sub = client.node.create_subscription(ImapState, "/imap/state", lambda m: states.append(m.state), LATCHED)
        try:
            task = client.call_async(HandOver, "/imap/hand_over", object_id="soup_can", giver="qarm",
                                     receiver="qarm2", seed=1)
            deadline = time.monotonic() + 900
            while "r_approach" not in states and not task.done() and time.monotonic() < deadline:
                time.sleep(0.01)
            assert "r_approach" in states, (states, task.done() and task.result())
            path = client.latest(JointTrajectory, "/xarm2/trajectory", timeout=60,   # the receiver's motion begun
                                 where=lambda m: len(m.points) > 1)
            aid = client.latest(GenomState, "/imap/genom_state", timeout=30,
                                where=lambda m: any(a.request == "hand_over" for a in m.activities)).activities[0].id
            assert client.call(AbortActivity, "/imap/abort_activity", id=aid).success
            reply = client.wait(task, 120)
        finally:
            with client.lock:
                client.node.destroy_subscription(sub)
        assert not reply.success and reply.exception == "genom::interrupted", (reply.exception, reply.detail)
        assert client.latest(ImapState, "/imap/state", timeout=30).state == "aborted"
        stops = [c for c in reply.calls if c.state.startswith("halt")]
        assert [c.name for c in stops] == ["qarm", "qarm"] and all(c.flag for c in stops), [
            (c.state, c.name, c.flag, c.exception) for c in reply.calls]
        assert {c.request for c in stops} == {"/qarm/stop", "/qarm2/stop"}
        # both robots at rest (qarm decelerates within its limits), the receiver short of its path's end
        for robot in ("qarm", "qarm2"):
            deadline, before = time.monotonic() + 30, None
            while True:
                q = np.array(client.latest(JointState, f"/{robot}/state", timeout=30).position)
                if before is not None and np.abs(q - before).max() < 1e-6:
                    break
                assert time.monotonic() < deadline, f"{robot} still moves after the abort"
                before = q
                time.sleep(0.5)
        rest = client.latest(JointState, "/qarm2/state", timeout=30)
        end = dict(zip(path.joint_names, path.points[-1].positions))
        at = dict(zip(rest.name, rest.position))
        assert max(abs(at[n] - v) for n, v in end.items()) > 1e-3, "the receiver ran its whole approach"
        can = next(o for o in client.latest(Objects, "/objmod/poses", timeout=30).objects if o.id == "soup_can")
        assert list(can.held_by) == ["qarm"], can.held_by     # the receiver never closed on it
