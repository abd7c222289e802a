"""The pick-and-place task of thesis 2.3 end to end across every module (imap_node's machine, Fig. 2.3):
the demo run (graph, recorder, supervisor), its bag, and an unreachable target."""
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
from imap_node.fsm import PICK_AND_PLACE

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
UP_WAIT = 300.0                       # s for a graph to come up on a loaded machine
pytestmark = pytest.mark.timeout(900)   # the module's demo and graphs on a loaded machine (fixtures count)
UP = ("--timeout", str(UP_WAIT))


def _success_path(rows, state="placements"):
    """The states of the machine when every flag is true."""
    table, path = {r.state: r for r in rows}, []
    while state in table:
        path.append(state)
        state = table[state].on_true
    return path


OPERATOR_STATES = _success_path(PICK_AND_PLACE)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    bag, summary = str(out / "run.mcap"), str(out / "summary.json")
    run = subprocess.run(["imap", "demo", "--bag", bag, "--json", summary, "--log", str(out / "demo.log"),
                          "--seed", "1"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    return run, bag, json.load(open(summary)) if os.path.exists(summary) else None


def test_the_soup_can_ends_on_the_kitchen_table_and_every_operator_flag_is_true(demo):
    run, _, summary = demo
    assert run.returncode == 0, run.stdout + run.stderr
    assert summary["success"] and summary["ok"]
    assert summary["distance"] <= 0.01 and summary["angle"] <= math.radians(5)
    states = [c["state"] for c in summary["calls"]]
    # a grasp may be refused (CT_op / PP_op false -> next_grasp) before one works: the last of each
    assert [s for s in states if s != "next_grasp"][-len(OPERATOR_STATES) + 2:] == OPERATOR_STATES[2:]
    last = {c["state"]: c for c in summary["calls"]}
    assert all(last[s]["flag"] for s in OPERATOR_STATES), summary["calls"]
    assert "OK" in run.stdout and "planning" in run.stdout
    assert os.path.getsize(os.path.join(os.path.dirname(summary["bag"]), "run.rrd")) > 100_000   # its pictures


def test_the_recorded_bag_holds_posters_requests_and_replies(demo):
    _, bag, summary = demo
    assert os.path.getsize(bag) < 5e6
    decoders, topics, events = DecoderFactory(), {}, {}
    from imap_interfaces.srv import PickAndPlace

    with open(bag, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        for schema, channel, message in reader.iter_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            if channel.topic == "/imap/pick_and_place/_service_event":
                ev = deserialize_message(message.data, PickAndPlace.Event)
                events.setdefault("pick", []).append(ev)
            elif channel.topic in ("/imap/state", "/qarm/state", "/objmod/objects"):
                last = decoders.decoder_for("cdr", schema)(message.data)
                events[channel.topic] = last
    for poster in ("/imap/state", "/qarm/state", "/objmod/objects", "/gp/path", "/xarm/trajectory"):
        assert topics.get(poster), f"{poster} not recorded: {sorted(topics)}"
    for request in ("/gp/plan_grasp_set", "/gp/check_compatibility", "/gp/plan_path", "/xarm/track_path",
                    "/fingm/close", "/objmod/attach", "/objmod/detach"):
        assert topics.get(f"{request}/_service_event", 0) >= 2, request   # request and reply
    pick = events["pick"]
    assert [len(e.request) for e in pick] == [1, 0] and pick[1].response[0].success
    assert pick[0].request[0].object_id == "soup_can"
    final_state = events["/imap/state"]
    last = {c.state: c.flag for c in final_state.calls}   # a refused grasp or a second transfer try on the way
    assert final_state.state == "done" and all(last[s] for s in OPERATOR_STATES if s in last), final_state.calls
    can = next(o for o in events["/objmod/objects"].objects if o.id == "soup_can")
    assert abs(can.pose.position.y - 1.67) < 0.05 and len(events["/qarm/state"].position) == 11


def test_an_unreachable_target_ends_with_no_regrasp_and_nothing_moved(client):
    from imap_interfaces.msg import Objects
    from imap_interfaces.srv import PickAndPlace
    from sensor_msgs.msg import JointState

    with Graph(os.path.join(ROOT, "graphs", "imap.yaml"), *UP, "-p", "qarm.time_scale:=4.0", timeout=UP_WAIT):
        before = client.latest(Objects, "/objmod/objects", where=lambda m: any(o.id == "soup_can" for o in m.objects))
        q0 = np.array(client.latest(JointState, "/qarm/state").position)
        req = dict(object_id="soup_can", seed=1)
        reply = client.call(PickAndPlace, "/imap/pick_and_place", timeout=120,
                            target=_pose(0.0, 1.75, 2.6), **req)   # 2.6 m up: out of the arm's reach
        assert not reply.success and reply.exception == "imap::no_regrasp", reply.detail
        assert [c.name for c in reply.calls][:2] == ["SG_op", "CT_op"] and reply.calls[-1].name == "RG_op"
        assert not any(c.name in ("PP_op", "xarm", "fingm", "ObjMod") for c in reply.calls)
        after = client.latest(Objects, "/objmod/objects")
        pose = {o.id: o.pose for o in after.objects}
        p0 = next(o.pose for o in before.objects if o.id == "soup_can")
        assert pose["soup_can"] == p0
        q1 = np.array(client.latest(JointState, "/qarm/state").position)
        assert np.abs(q1 - q0).max() < 1e-9
        bad = client.call(PickAndPlace, "/imap/pick_and_place", timeout=30, object_id="ghost",
                          target=_pose(0, 0, 1))
        assert not bad.success and bad.exception == "imap::unknown_object"


def _pose(x, y, z):
    from geometry_msgs.msg import Pose

    p = Pose()
    p.position.x, p.position.y, p.position.z, p.orientation.w = float(x), float(y), float(z), 1.0
    return p


def test_aborting_the_task_while_the_robot_moves_stops_the_robot(client):
    import time

    from imap_interfaces.msg import GenomState, ImapState
    from imap_interfaces.srv import AbortActivity, PickAndPlace
    from sensor_msgs.msg import JointState

    from helpers import LATCHED

    with Graph(os.path.join(ROOT, "graphs", "imap.yaml"), *UP, "-p", "qarm.time_scale:=1.0", timeout=UP_WAIT):
        states = []   # one subscription kept for the test (the client's executor keeps spinning)
        with client.lock:
            sub = client.node.create_subscription(ImapState, "/imap/state", lambda m: states.append(m.state), LATCHED)
        task = client.call_async(PickAndPlace, "/imap/pick_and_place", object_id="soup_can",
                                 support_id="kitchen_table", target=_pose(0.0, 1.75, 0.72), seed=1)
        deadline = time.monotonic() + 90
        while "approach" not in states and not task.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert "approach" in states, (states, task.done() and task.result())
        time.sleep(0.3)   # the arm is on its way to the can
        aid = client.latest(GenomState, "/imap/genom_state",
                            where=lambda m: any(a.request == "pick_and_place" for a in m.activities)).activities[0].id
        assert client.call(AbortActivity, "/imap/abort_activity", id=aid).success
        reply = client.wait(task, 30)
        assert not reply.success and reply.exception == "genom::interrupted"
        assert client.latest(ImapState, "/imap/state").state == "aborted"
        time.sleep(1.0)   # qarm decelerates within its limits
        q1 = np.array(client.latest(JointState, "/qarm/state").position)
        time.sleep(0.5)
        q2 = np.array(client.latest(JointState, "/qarm/state").position)
        assert np.abs(q2 - q1).max() < 1e-6, "the robot still moves after the abort"
        with client.lock:
            client.node.destroy_subscription(sub)


def test_imap_fsm_prints_the_machine_table():
    out = subprocess.run(["imap", "fsm", "pick_and_place"], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0
    lines = out.stdout.splitlines()
    rows = [line.split() for line in lines[3:lines.index("")]]
    assert [(r[0], r[1], r[2]) for r in rows] == [(r.state, r.operator, r.request.split()[0]) for r in PICK_AND_PLACE]
    assert OPERATOR_STATES[0] == "placements" and OPERATOR_STATES[-1] == "leave" and len(OPERATOR_STATES) == 13
    names = {r.state for r in PICK_AND_PLACE}
    ends = {"done", "failed"}
    assert all(r.on_true in names | ends or r.on_true.startswith("!") for r in PICK_AND_PLACE)
    assert all(r.on_false in names | ends or r.on_false.startswith("!") for r in PICK_AND_PLACE)
    assert all(r.client or r.operator == "choose" for r in PICK_AND_PLACE)   # every call names its client
    # a failure after the attach takes the recovery branch, which ends with the task's first failure
    after = OPERATOR_STATES[OPERATOR_STATES.index("attach") + 1:OPERATOR_STATES.index("open")]
    table = {r.state: r for r in PICK_AND_PLACE}

    def recovers(state):   # its flag false leads (through a second try: transfer_along) to put_back
        r = table[state]
        while r.on_false != "put_back":
            if r.on_false not in table or r.on_false == state:
                return False
            r = table[r.on_false]
        return bool(r.fails)
    assert all(recovers(s) for s in after + ["rg_" + s for s in after])   # the regrasp steps' rows too
    bad = subprocess.run(["imap", "fsm", "juggle"], capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and "pick_and_place" in bad.stderr
