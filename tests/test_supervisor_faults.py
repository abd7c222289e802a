"""The supervisor across processes when things go wrong (issues 12 and 14): a module killed during the
approach ends the task with imap::module_lost and the supervisor takes new tasks; a failure after the
attach puts the object back on a support, released, ObjMod, qarm and the reply agreeing."""
from __future__ import annotations

import os
import re
import signal
import time

import numpy as np
import pytest
import yaml

from helpers import LATCHED, Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
UP_WAIT = 300.0                       # s for a graph to come up on a loaded machine
UP = ("--timeout", str(UP_WAIT))
pytestmark = pytest.mark.timeout(900)


def _pose(x, y, z):
    from geometry_msgs.msg import Pose

    p = Pose()
    p.position.x, p.position.y, p.position.z, p.orientation.w = float(x), float(y), float(z), 1.0
    return p


def _split_graph(tmp_path, alone: str):
    """graphs/imap.yaml as two graph files: every module but `alone`, and `alone` by itself (so that
    killing it does not make `imap up` stop the others)."""
    with open(os.path.join(ROOT, "graphs", "imap.yaml")) as f:
        mods = yaml.safe_load(f)["modules"]
    for m in mods.values():   # the scene path relative to the project, as `imap up` sees it from ROOT
        if "scene" in (m.get("parameters") or {}):
            m["parameters"]["scene"] = os.path.join(ROOT, m["parameters"]["scene"])
    rest, one = tmp_path / "rest.yaml", tmp_path / f"{alone}.yaml"
    rest.write_text(yaml.safe_dump({"modules": {k: v for k, v in mods.items() if k != alone}}))
    one.write_text(yaml.safe_dump({"modules": {alone: mods[alone]}}))
    return str(rest), str(one)


def _pid(graph: Graph, name: str) -> int:
    line = next(x for x in graph.lines if "ready" in x)
    return int(re.search(rf"/{name} \(pid (\d+)\)", line).group(1))


def _states(client):
    from imap_interfaces.msg import ImapState

    states = []
    with client.lock:
        sub = client.node.create_subscription(ImapState, "/imap/state", lambda m: states.append(m.state), LATCHED)
    return states, sub


def _wait_for(states, task, state, timeout=120):
    deadline = time.monotonic() + timeout
    while state not in states and not task.done() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert state in states, (states, task.done() and task.result())


@pytest.mark.parametrize("module, during", [
    ("qarm", "approach"),
    ("xarm", "approach"),
    ("gp", "grasps")])
def test_a_module_killed_during_a_pick_and_place_ends_it_with_module_lost_and_the_next_task_succeeds(
        client, tmp_path, module, during):
    """kill -9 of qarm or xarm while the arm moves to the can, of gP while it plans the grasps:
    imap::module_lost naming it within 10 s, `imap up` restarts it, the next task succeeds."""
    from imap_interfaces.msg import GenomState
    from imap_interfaces.srv import PickAndPlace
    from sensor_msgs.msg import JointState

    rest, alone = _split_graph(tmp_path, module)
    real_time = ("-p", "qarm.time_scale:=1.0")   # the arm moves long enough to be caught moving
    with Graph(alone, *UP, *(real_time if module == "qarm" else ()), timeout=UP_WAIT) as one, \
            Graph(rest, *UP, *(() if module == "qarm" else real_time), timeout=UP_WAIT):
        states, sub = _states(client)
        client.client(PickAndPlace, "/imap/pick_and_place", timeout=60)   # discovered (a loaded machine)
        task = client.call_async(PickAndPlace, "/imap/pick_and_place", object_id="soup_can",
                                 support_id="kitchen_table", target=_pose(0.0, 1.75, 0.72), seed=1)
        _wait_for(states, task, during)
        if during == "approach":
            q0 = np.array(client.latest(JointState, "/qarm/state").position)
            client.latest(JointState, "/qarm/state", timeout=60,   # the arm is on its way to the can
                          where=lambda m: np.abs(np.array(m.position) - q0).max() > 1e-3)
        os.kill(_pid(one, module), signal.SIGKILL)
        killed, killed_wall = time.monotonic(), time.time()
        reply = client.wait(task, 30)
        assert time.monotonic() - killed < 10.0
        assert not reply.success and reply.exception == "imap::module_lost", (reply.exception, reply.detail)
        assert module in reply.detail
        called = [c.state for c in reply.calls]
        assert during in called and called[-1] == "halt", called   # the robot is stopped
        assert states[-1] == "imap::module_lost"
        dead = _pid(one, module)   # `imap up` restarts it (respawn); qarm where the robot was
        deadline = time.monotonic() + 120
        while not [p for n, p in re.findall(r"/(\w+) \(pid (\d+)", "".join(one.lines)) if int(p) != dead]:
            assert time.monotonic() < deadline, "".join(one.lines)
            time.sleep(0.05)
        # the new process is up: its own genom_state (a user waits for the module to come back, as
        # `imap up` prints it; the supervisor then waits RESTART_SETTLE before its first request to it)
        client.latest(GenomState, f"/{module}/genom_state", timeout=120,
                      where=lambda m: m.stamp.sec + 1e-9 * m.stamp.nanosec > killed_wall)
        again = client.call(PickAndPlace, "/imap/pick_and_place", timeout=300, object_id="soup_can",
                            support_id="kitchen_table", target=_pose(0.0, 1.75, 0.72), seed=1)
        assert again.exception != "genom::busy"
        assert again.success, (again.exception, again.detail)   # the next task succeeds
        with client.lock:
            client.node.destroy_subscription(sub)


def test_no_transfer_path_after_the_attach_puts_the_can_back_on_its_table_released(client):
    from imap_interfaces.msg import Objects
    from imap_interfaces.srv import LoadObject, PickAndPlace
    from sensor_msgs.msg import JointState

    with Graph(os.path.join(ROOT, "graphs", "imap.yaml"), *UP, "-p", "qarm.time_scale:=4.0", timeout=UP_WAIT):
        start = next(o.pose for o in client.latest(Objects, "/objmod/objects", where=lambda m: any(
            o.id == "soup_can" for o in m.objects)).objects if o.id == "soup_can")
        states, sub = _states(client)
        client.client(PickAndPlace, "/imap/pick_and_place", timeout=60)
        target = _pose(0.0, 1.75, 0.72)
        task = client.call_async(PickAndPlace, "/imap/pick_and_place", object_id="soup_can",
                                 support_id="kitchen_table", target=target, seed=1)
        _wait_for(states, task, "approach")
        # CT_op found the target reachable; now a crate stands there: the transfer cannot be planned
        crate = client.call(LoadObject, "/objmod/load_object", id="crate", source="box:0.5,0.5,0.5",
                            pose=_pose(0.0, 1.75, 0.98))
        assert crate.success, crate.detail
        reply = client.wait(task, 240)
        assert not reply.success and reply.exception == "imap::no_path", (reply.exception, reply.detail)
        states_called = [c.state for c in reply.calls]
        assert "attach" in states_called and "put_back_detach" in states_called, \
            "\n".join(f"{c.state} {c.flag} {c.exception} {c.detail}" for c in reply.calls)
        # a placement may be refused (CT_op, PP_op) before one is reached; from there every flag is true
        down = ["put_back_transfer", "put_back_carry", "put_back_open", "put_back_detach"]
        i = states_called.index("put_back_detach") + 1
        assert states_called[i - len(down):i] == down and all(c.flag for c in reply.calls[i - len(down):i]), \
            "\n".join(f"{c.state} {c.flag} {c.exception} {c.detail}" for c in reply.calls)
        assert "soup_can rests on living_table" in reply.detail and "released" in reply.detail
        objects = client.latest(Objects, "/objmod/objects")
        can = next(o for o in objects.objects if o.id == "soup_can")
        assert not can.attached
        assert can.pose == reply.final_pose
        p, s = can.pose.position, start.position
        assert abs(p.z - s.z) < 0.01 and np.hypot(p.x - 1.4, p.y) < 0.4   # standing on the living table
        q1 = np.array(client.latest(JointState, "/qarm/state").position)
        time.sleep(0.5)
        q2 = np.array(client.latest(JointState, "/qarm/state").position)
        assert np.abs(q2 - q1).max() < 1e-6   # the robot is at rest
        moved = next(o.pose for o in client.latest(Objects, "/objmod/objects").objects if o.id == "soup_can")
        assert moved == can.pose   # and no longer carries the can
        with client.lock:
            client.node.destroy_subscription(sub)
