"""Fuzz every module's services (issue 14): hypothesis draws batches of hostile requests
(tests/fuzz_requests.py) sent at once from three client nodes to the whole graph, some while a
module is busy with a real request. Every reply arrives within its deadline, none is
genom::internal_error, no module process dies, and no poster changes in a batch unless a request
of it (or of the batch before: a poster may arrive after its reply) that could write it ran: a
request refused (genom::bad_input, genom::busy) changes nothing."""
from __future__ import annotations

import os
import re
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings, strategies as st

from fuzz_requests import ALL, ARM_STATE, request
from helpers import LATCHED, ClientNode, Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BATCHES = 340   # batches of 4 to 12 requests (derandomized: ~6.5 a batch): > 2,000 requests
EXAMPLES = int(os.environ.get("IMAP_FUZZ_EXAMPLES", BATCHES))
DEADLINE = {"objmod": 15.0, "qarm": 60.0, "xarm": 60.0, "fingm": 60.0, "gp": 180.0, "imap": 240.0, "camera": 30.0,
            "/objmod/load_scene": 120.0,         # reloading the kitchen reads its YCB meshes (a loaded machine)
            "/objmod/model_from_views": 300.0}   # one view: a path, a motion, a capture, the fusion
UP_WAIT = 300.0
POSTER_LAG = 10.0   # s a request's posters (a busy one's too) may still arrive after its reply (another writer
                    # than the reply's: DDS orders no two writers; a pick-and-place's last /fingm/state, 2 loaded cores)
SLOW = 10.0   # s: a reply this late is printed with its request
REFUSALS = {"genom::bad_input", "genom::busy"}   # refused before any work: nothing may change
pytestmark = pytest.mark.timeout(1500)


def _posters(node: ClientNode):
    """The latest message of every poster a request can change (kept by subscriptions)."""
    from imap_interfaces.msg import FingmState, Grasp, ImapState, Objects
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    latest, subs = {"arrived": time.monotonic()}, []

    def keep(topic, m):
        latest[topic] = m
        if topic != "/qarm/state":
            latest["arrived"] = time.monotonic()
    types = {"/objmod/objects": Objects, "/qarm/state": JointState, "/fingm/state": FingmState,
             "/gp/grasp": Grasp, "/gp/path": JointTrajectory, "/xarm/trajectory": JointTrajectory,
             "/imap/state": ImapState}
    for topic, t in types.items():
        with node.lock:
            subs.append(node.node.create_subscription(t, topic, lambda m, k=topic: keep(k, m), LATCHED))
    return latest, subs


def _value(topic, msg):
    """What a refused request must not change: qarm's configuration (not its clock), else the message."""
    from rclpy.serialization import serialize_message

    if msg is None:
        return None
    if topic == "/qarm/state":
        return tuple(msg.name), tuple(np.round(msg.position, 9))
    if topic == "/objmod/objects":   # not the stamp of a republished, unchanged world
        return tuple((o.id, o.revision, o.attached, serialize_message(o.pose)) for o in msg.objects)
    if hasattr(msg, "header"):
        stamp, msg.header.stamp = msg.header.stamp, type(msg.header.stamp)()
        try:
            return serialize_message(msg)
        finally:
            msg.header.stamp = stamp
    return serialize_message(msg)


def _written_before(msg, wall: float) -> bool:
    """The poster's header is stamped (its writer's clock, this machine's) before `wall`."""
    stamp = getattr(getattr(msg, "header", None), "stamp", None)
    return stamp is not None and (stamp.sec or stamp.nanosec) and stamp.sec + 1e-9 * stamp.nanosec < wall


def _describe(msg) -> str:
    """A changed poster, legibly: a trajectory's joints, points and duration; else its type."""
    points = getattr(msg, "points", None)
    if points is not None:
        end = points[-1].time_from_start if points else None
        return (f"{type(msg).__name__} {list(msg.joint_names)[:8]} {len(points)} points"
                + (f", {end.sec + 1e-9 * end.nanosec:.2f} s" if end else "")
                + f" stamped {msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec:.3f}")
    return type(msg).__name__


class Busy:
    """A real request running in the background (the module is busy while the batch arrives)."""

    def __init__(self, name, fut, writes, deadline):
        self.name, self.fut, self.writes, self.deadline = name, fut, writes, time.monotonic() + deadline


def _busy_request(k: int, node: ClientNode):
    from geometry_msgs.msg import Pose
    from imap_interfaces.srv import Goto, PickAndPlace, PlanGrasp
    from sensor_msgs.msg import JointState

    kind = "imap" if k == 3 else ("gp", "qarm")[k % 2]   # one pick-and-place
    if kind == "gp":
        return Busy("/gp/plan_grasp", node.call_async(PlanGrasp, "/gp/plan_grasp", object_id="soup_can", seed=k),
                    {"/gp/grasp", "/gp/path"}, DEADLINE["gp"])
    if kind == "qarm":   # a slow motion and back
        q = 0.3 if k % 8 < 4 else 0.0
        return Busy("/qarm/goto", node.call_async(Goto, "/qarm/goto", speed_scale=0.05,
                                                  target=JointState(name=["j1"], position=[q])),
                    ARM_STATE, DEADLINE["qarm"])
    target = Pose()
    target.position.x, target.position.y, target.position.z, target.orientation.w = 0.0, 1.75, 0.72, 1.0
    return Busy("/imap/pick_and_place", node.call_async(PickAndPlace, "/imap/pick_and_place", object_id="soup_can",
                                                        support_id="kitchen_table", target=target, seed=1),
                ALL, DEADLINE["imap"])


def _pids(graph: Graph) -> dict[str, int]:
    line = next(x for x in graph.lines if "ready" in x)
    return {n: int(p) for n, p in re.findall(r"/(\w+) \(pid (\d+)\)", line)}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:
        return f.read().split(")")[-1].split()[0] != "Z"


def test_thousands_of_hostile_requests_get_timely_named_replies_and_change_nothing(client):
    graph_file = os.path.join(ROOT, "graphs", "imap.yaml")
    with Graph(graph_file, "--timeout", str(UP_WAIT), "-p", "qarm.time_scale:=20.0", timeout=UP_WAIT) as graph:
        pids = _pids(graph)
        assert set(pids) == {k for k in DEADLINE if "/" not in k}, pids
        clients = [client] + [ClientNode(f"fuzz{i}") for i in range(2)]
        latest, subs = _posters(client)
        deadline = time.monotonic() + 60
        # the graph settled: the scene on ObjMod's poster, no other poster arriving for 3 s but qarm's
        while ("soup_can" not in {o.id for o in getattr(latest.get("/objmod/objects"), "objects", [])}
               or time.monotonic() - latest["arrived"] < 3.0):
            assert time.monotonic() < deadline, sorted(latest)
            time.sleep(0.01)
        stats = {"requests": 0, "examples": 0, "refused": {}, "succeeded": {}, "slowest": {}, "wrote": {}}
        busy: list[Busy] = []

        @settings(max_examples=EXAMPLES, deadline=None, database=None, derandomize=True,
                  phases=[Phase.generate], suppress_health_check=list(HealthCheck))
        @given(st.lists(request(), min_size=4, max_size=12))
        def batch(reqs):
            k = stats["examples"]
            stats["examples"] += 1
            for b in [b for b in busy if b.fut.done()]:   # a busy request ended: it may not have failed inside
                rep = b.fut.result()
                assert rep.exception != "genom::internal_error", (b.name, rep.detail)
                stats["wrote"].update(dict.fromkeys(b.writes, time.monotonic()))   # its posters may lag its reply
                busy.remove(b)
            assert all(time.monotonic() < b.deadline for b in busy), [b.name for b in busy]
            if k % 20 == 5 and not busy:
                busy.append(_busy_request(k // 20, client))
            was, began = latest.copy(), time.time()
            before = {t: _value(t, m) for t, m in was.items() if t != "arrived"}   # (a callback may add one)
            sent = []
            for i, (name, srv, fields, writes) in enumerate(reqs):
                c = clients[i % len(clients)]
                c.client(srv, name, timeout=30)
                fut = c.call_async(srv, name, **fields)
                arrived = []
                fut.add_done_callback(lambda f, a=arrived: a.append(time.monotonic()))
                sent.append((name, fields, writes, time.monotonic(), fut, arrived))
            # posters a success may change (a success of the batch before too: a poster may arrive
            # after the reply)
            now = time.monotonic()   # what a request that ran may still write: its posters can lag its reply
            changed_by = set().union({t for t, at in stats["wrote"].items() if now - at < POSTER_LAG},
                                     *(b.writes for b in busy))
            for name, fields, writes, t0, fut, arrived in sent:
                module = name.split("/")[1]
                limit = DEADLINE.get(name, DEADLINE[module])
                while not fut.done():
                    assert time.monotonic() - t0 < limit, f"{name}: no reply in {limit} s to {fields}"
                    time.sleep(0.002)
                rep = fut.result()
                took = (arrived or [time.monotonic()])[0] - t0
                assert took < limit, f"{name}: reply after {took:.1f} s > {limit} s to {fields}"
                stats["slowest"][name] = max(stats["slowest"].get(name, 0.0), took)
                if took > SLOW:   # named in the output (pytest -s): what to look at when the run is long
                    print(f"fuzz: batch {k}: {name} took {took:.1f} s ({rep.exception or 'success'}): "
                          f"{repr(fields)[:400]}", flush=True)
                assert rep.exception != "genom::internal_error", (name, fields, rep.detail)
                assert rep.success or rep.exception, (name, fields)
                tally = stats["succeeded" if rep.success else "refused"]
                tally[name] = tally.get(name, 0) + 1
                if rep.success or rep.exception not in REFUSALS:   # it ran (a failure may have acted first:
                    changed_by |= writes                             # fingers closed without contact)
                    stats["wrote"].update(dict.fromkeys(writes, time.monotonic()))
            stats["requests"] += len(reqs)
            after = {t: _value(t, m) for t, m in latest.copy().items() if t != "arrived"}   # (a callback may add one)
            # (a poster's first value arriving, latched, after discovery is no change)
            # (the supervisor's /imap/state reports a task that began and failed: not a refusal's change)
            # (a poster stamped before the batch began was written before it: delivered late to this client,
            # busy building and serialising the batch's meshes, not changed by the batch)
            changed = {t for t in after if t in before and after[t] != before[t] and t not in changed_by
                       and t != "/imap/state" and not _written_before(latest[t], began)}
            if changed:
                print("fuzz: changed", changed, {t: (_describe(was[t]), _describe(latest[t])) for t in changed},
                      [b.name for b in busy], {t: round(now - at, 1) for t, at in stats["wrote"].items()},
                      [(n, f.result().exception, repr(fl)[:300]) for n, fl, _, _, f, _ in sent], flush=True)
            assert not changed, (changed, {t: (_describe(was[t]), _describe(latest[t])) for t in changed},
                                 [(n, f) for n, f, *_ in sent], [b.name for b in busy],
                                 {t: round(now - at, 1) for t, at in stats["wrote"].items()})
            dead = [n for n, p in pids.items() if not _alive(p)]
            assert not dead, (dead, "".join(graph.lines[-20:]))

        try:
            batch()
            for b in busy:
                rep = client.wait(b.fut, max(1.0, b.deadline - time.monotonic()))
                assert rep.exception != "genom::internal_error", (b.name, rep.detail)
        finally:
            with client.lock:
                for s in subs:
                    client.node.destroy_subscription(s)
            for c in clients[1:]:
                c._stop = True
                c._thread.join(timeout=2)
                c.node.destroy_node()
            print("\nfuzz:", {k: v for k, v in stats.items() if k not in ("slowest", "wrote")})
            print("fuzz slowest reply per service (s):", {k: round(v, 2) for k, v in sorted(stats["slowest"].items())})
        assert stats["requests"] >= 2000 or EXAMPLES < BATCHES, stats["requests"]
        assert not [x for x in graph.lines if "died" in x], "".join(graph.lines)
        assert all(_alive(p) for p in pids.values())
