"""The supervisor's stage runner on the pick-and-place table, without ROS: scripted replies stand in for
the modules, so each branch (success, recovery after the attach, a module lost, a late reply) is
followed row by row."""
from __future__ import annotations

import dataclasses
import time
from types import SimpleNamespace

import pytest
from geometry_msgs.msg import Pose
from rclpy.task import Future
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from imap_interfaces.msg import ActivityInfo, GenomState, Grasp, ImapState, ManipulationStep, ObjectModel, Objects, Placement
from imap_interfaces.srv import PickAndPlace
from imap_node import stages, watch
from imap_node.node import CLIENTS, component
from imap_node.pick_and_place import PICK_AND_PLACE, Task


def _pose(x, y, z):
    p = Pose()
    p.position.x, p.position.y, p.position.z, p.orientation.w = x, y, z, 1.0
    return p


class Fake:
    """An activity context: posters read from `inputs`, requests answered by `answer(client, req)`."""

    def __init__(self, answer, state="grasps"):
        self.answer, self.sent = answer, []
        can = ObjectModel(id="can", pose=_pose(1.15, -0.2, 0.77))
        can.pose_in_tool.orientation.w = 1.0
        table = ObjectModel(id="living_table", fixed=True, support=True, pose=_pose(1.4, 0.0, 0.36))
        far = ObjectModel(id="kitchen_table", fixed=True, support=True, pose=_pose(0.0, 2.0, 0.36))
        self.inputs = {"objects": Objects(objects=[can, table, far])}
        self.inputs.update({f"life_{m}": GenomState(module=m) for m in watch.MODULES})
        self.ids = SimpleNamespace(state=ImapState(task="pick_and_place"))
        self.rep = PickAndPlace.Response()
        names = {m: m for m in watch.MODULES}
        self.local = SimpleNamespace(rows=stages.table(PICK_AND_PLACE), state=state, call=None,
                                     t=Task("can", "gripper3", 1, "", _pose(0.0, 1.75, 0.77), can.pose),
                                     watch=watch.Watch({c.name: c.service.split("/")[1].strip("{}")
                                                        for c in CLIENTS}, names))

    def read(self, name):
        return self.inputs.get(name)

    def write(self, poster, msg):
        pass

    def call(self, client, req):
        self.sent.append(client)
        f = self.future = Future()
        reply = self.answer(self, client, req)
        if reply is not None:
            f.set_result(reply)
        return f

    def run(self, periods=2000):
        """Step the machine until it ends: (exception or None, detail)."""
        for _ in range(periods):
            self.local.t.world = self.inputs["objects"]
            try:
                if stages.run(self, self.local, self.local.watch) == stages.ETHER:
                    return None, ""
            except stages.GenomError as e:
                return e.name, e.detail
        raise AssertionError(f"no end after {periods} periods in {self.local.state}")

    @property
    def states(self):
        return [c.state for c in self.ids.state.calls]


def _ok(fake, client, req, **fields):
    srv = next(c.type for c in CLIENTS if c.name == client)
    reply = srv.Response(success=True, **fields)
    if client == "SG_op":
        reply.grasps = [Grasp(object_id="can"), Grasp(object_id="can")]
    elif client == "SP_op":
        reply.placements = [Placement(pose=_pose(1.2, -0.1, 0.77))]
    elif client == "PP_op":
        reply.path = JointTrajectory(joint_names=["j1"], points=[JointTrajectoryPoint(positions=[0.0])])
    elif client == "attach":
        fake.inputs["objects"].objects[0].attached = True
    elif client == "detach":
        fake.inputs["objects"].objects[0].attached = False
    return reply


def _fail(client, name):
    srv = next(c.type for c in CLIENTS if c.name == client)
    return srv.Response(success=False, exception=name, detail="scripted")


def test_every_flag_true_follows_the_success_path_to_done():
    fake = Fake(_ok)
    assert fake.run() == (None, "")
    assert fake.states == ["grasps", "compatibility", "transit", "approach", "close", "attach", "transfer",
                           "carry", "open", "detach", "retreat", "leave"]


def test_a_refused_grasp_tries_the_next_then_rg_op_whose_refusal_ends_with_no_regrasp():
    def answer(fake, client, req):
        if client == "CT_op":
            return _fail(client, "gp::incompatible")
        if client == "RG_op":
            return _fail(client, "gp::no_regrasp")
        return _ok(fake, client, req)
    fake = Fake(answer)
    name, detail = fake.run()
    assert name == "imap::no_regrasp" and "gp::no_regrasp" in detail
    assert fake.states == ["grasps", "compatibility", "next_grasp", "compatibility", "next_grasp", "may_regrasp",
                           "regrasp"]
    assert "held" not in detail and "rests" not in detail   # never attached: nothing to say of it


def _step(x, support="living_table"):
    return ManipulationStep(grasp=Grasp(object_id="can", quality=x), placement=_pose(x, -0.2, 0.77),
                            support_id=support)


def _regrasping(steps, fail=lambda fake, client, req: None):
    """CT_op refuses SG_op's grasps (quality 0) and accepts RG_op's; RG_op answers `steps`."""
    def answer(fake, client, req):
        if client == "CT_op" and req.grasp.quality == 0.0:
            return _fail(client, "gp::incompatible")
        if client == "RG_op":
            return _ok(fake, client, req, steps=steps)
        return fail(fake, client, req) or _ok(fake, client, req)
    return Fake(answer)


MOTION = ["transit", "approach", "close", "attach", "transfer", "carry", "open", "detach", "retreat", "leave"]


def test_a_regrasp_of_two_steps_puts_it_down_once_then_places_it_with_the_last_grasp():
    steps = [_step(1.3), _step(0.5, "kitchen_table")]
    fake = _regrasping(steps)
    assert fake.run() == (None, "")
    assert fake.states == ["grasps", "compatibility", "next_grasp", "compatibility", "next_grasp", "may_regrasp",
                           "regrasp", "regrasp_step", *("rg_" + m for m in MOTION), "regrasp_step", "regrasp_final",
                           "compatibility", *MOTION]
    assert fake.sent.count("attach") == 2 and fake.sent.count("detach") == 2
    t = fake.local.t
    assert t.grasps == [steps[1].grasp] and t.target == steps[1].placement and t.picked == steps[0].placement


def test_a_regrasp_whose_last_grasp_fails_ends_with_needs_regrasp_without_asking_rg_op_again():
    fake = _regrasping([_step(1.3)], lambda f, c, r: _fail(c, "gp::no_path") if c == "PP_op" else None)
    name, detail = fake.run()
    assert name == "imap::needs_regrasp" and "RG_op's manipulation path" in detail
    assert fake.sent.count("RG_op") == 1
    assert fake.states[-5:] == ["regrasp_final", "compatibility", "transit", "next_grasp", "may_regrasp"]


def test_a_failure_in_rg_carry_puts_the_object_back_and_ends_with_execution_failed():
    carried = []

    def fail(fake, client, req):
        if client == "xarm" and fake.local.state == "rg_carry" and not carried:
            carried.append(1)
            return _fail(client, "xarm::tracking_error")
    fake = _regrasping([_step(1.3), _step(0.5)], fail)
    name, detail = fake.run()
    assert name == "imap::execution_failed" and "xarm::tracking_error" in detail
    assert fake.states[fake.states.index("rg_carry"):] == [
        "rg_carry", "put_back", "put_back_placements", "put_back_check", "put_back_transfer", "put_back_carry",
        "put_back_open", "put_back_detach", "put_back_retreat", "put_back_leave"]
    assert "can rests on living_table" in detail and not fake.inputs["objects"].objects[0].attached


def test_no_transfer_path_puts_the_object_back_on_the_nearest_support_and_ends_with_no_path():
    plans = []

    def answer(fake, client, req):
        if client == "PP_op":
            plans.append(req)
            if req.holding and len([r for r in plans if r.holding]) <= 3:   # the transfers to the target
                return _fail(client, "gp::no_path")
        return _ok(fake, client, req)
    fake = Fake(answer)
    name, detail = fake.run()
    assert name == "imap::no_path" and "gp::no_path" in detail
    assert "can rests on living_table" in detail and "released" in detail
    assert fake.states[fake.states.index("transfer"):] == [
        "transfer", "transfer_along", "transfer_again", "put_back", "put_back_placements", "put_back_check",
        "put_back_transfer", "put_back_carry", "put_back_open", "put_back_detach", "put_back_retreat", "put_back_leave"]
    assert not fake.inputs["objects"].objects[0].attached
    first, _, again = [r for r in plans if r.holding][:3]       # the retry: another seed, a longer budget
    assert again.seed == first.seed + 1 and again.time_budget == pytest.approx(3 * first.time_budget)


def test_a_transfer_found_on_the_second_try_is_carried():
    def answer(fake, client, req):
        if client == "PP_op" and req.holding and req.time_budget <= 5.0:   # only the longer retry finds one
            return _fail(client, "gp::no_path")
        return _ok(fake, client, req)
    fake = Fake(answer)
    assert fake.run() == (None, "")
    i = fake.states.index("transfer")
    assert fake.states[i:i + 4] == ["transfer", "transfer_along", "transfer_again", "carry"]


def test_when_nothing_can_put_it_back_the_reply_says_the_object_is_held():
    def answer(fake, client, req):
        if client == "PP_op" and req.holding:
            return _fail(client, "gp::no_path")
        return _ok(fake, client, req)
    fake = Fake(answer)
    name, detail = fake.run()
    assert name == "imap::no_path" and "can is held by the gripper3" in detail
    tried = [c.detail for c in fake.ids.state.calls if c.state in ("put_back", "put_back_start") and c.flag]
    assert tried == ["living_table, the nearest support not tried", "kitchen_table, the nearest support not tried",
                     "the pose it was picked at"]


def test_a_module_without_sign_of_life_is_lost_and_the_robot_is_halted(monkeypatch):
    monkeypatch.setattr(watch, "LOST_AFTER", 0.05)

    def answer(fake, client, req):
        if client == "xarm":
            return None                           # never replies: its process died
        return _ok(fake, client, req)
    fake = Fake(answer)
    fake.local.watch.seen = {m: (fake.inputs[f"life_{m}"], time.time() + (m != "xarm") * 1e6)
                             for m in watch.MODULES}   # only xarm falls silent
    name, detail = fake.run(periods=10**7)
    assert name == "imap::module_lost" and "xarm was lost during /xarm/track_path" in detail
    assert fake.states[-2:] == ["approach", "halt"] and fake.sent[-1] == "stop"


def test_a_late_reply_ends_with_timeout_and_the_robot_is_halted(monkeypatch):
    monkeypatch.setattr(watch, "CANCEL_WAIT", 0.05)   # the late call never ends (its module never lists it)
    rows = stages.table(PICK_AND_PLACE)
    rows["grasps"] = dataclasses.replace(rows["grasps"], deadline=lambda t: 0.01)
    fake = Fake(lambda f, c, r: None if c == "SG_op" else _ok(f, c, r))
    fake.local.rows = rows
    name, detail = fake.run(periods=10**7)
    assert name == "imap::timeout" and "/gp/plan_grasp_set" in detail
    assert fake.states == ["grasps", "halt"]


def test_a_call_given_up_on_is_aborted_once_its_module_lists_it_and_the_reply_waits_for_its_end():
    """The motion request on its way when the supervisor gives up (late) is not listed by xarm yet: the
    robot is halted at once, the request aborted when xarm lists it, and the task replies after it ended."""
    rows = stages.table(PICK_AND_PLACE)
    rows["approach"] = dataclasses.replace(rows["approach"], deadline=lambda t: 0.01)
    aborted = []

    def answer(fake, client, req):
        if client == "xarm":
            fake.motion = fake.future
            return None                                   # xarm has not even begun it
        if client == "abort_xarm":
            aborted.append(req.id)
        return _ok(fake, client, req)
    fake = Fake(answer, state="approach")
    fake.local.rows = rows
    end = time.monotonic() + 60
    while "stop" not in fake.sent and time.monotonic() < end:   # the deadline passes, the robot is halted
        assert stages.run(fake, fake.local, fake.local.watch) != stages.ETHER
    for _ in range(100):
        assert stages.run(fake, fake.local, fake.local.watch) != stages.ETHER
    assert fake.states == ["approach", "halt"] and fake.sent[-1] == "stop" and not aborted   # halted, waiting
    now = time.time()
    fake.inputs["life_xarm"] = GenomState(module="xarm", activities=[
        ActivityInfo(id=3, request="track_path", started=_stamp(now - 60)),     # an older one: not ours
        ActivityInfo(id=4, request="track_path", started=_stamp(now))])
    for _ in range(5):
        assert stages.run(fake, fake.local, fake.local.watch) != stages.ETHER
    assert aborted == [4]                                 # once, and only the one sent by the task
    fake.motion.set_result(_fail("xarm", "genom::interrupted"))
    name, detail = fake.run()
    assert name == "imap::timeout" and "/xarm/track_path" in detail


def test_an_abandoned_call_to_a_module_that_died_is_settled_at_once():
    """gP killed while it plans (module_lost): its respawned process never had the call, so the task
    does not wait CANCEL_WAIT for it to end before it replies."""
    began = time.time() - 60.0
    inputs = {"life_gp": GenomState(module="gp", started=_stamp(began), stamp=_stamp(time.time()))}
    a = SimpleNamespace(read=inputs.get, call=lambda *args: Future())
    w = watch.Watch({"SG_op": "gp"}, {"gp": "gp"})
    call = watch.Call("SG_op", "plan_grasp_set", Future(), time.monotonic(), 60.0, None, sent_at=time.time())
    w.abandon(a, call)
    inputs["life_gp"] = GenomState(module="gp", started=_stamp(began), stamp=_stamp(time.time()))   # it plans on
    assert not w.settled(a)                       # alive and the call not ended: the task waits
    inputs["life_gp"] = GenomState(module="gp", started=_stamp(time.time() + 0.5),   # a new process
                                   stamp=_stamp(time.time() + 0.5))
    assert w.settled(a)


def _stamp(t: float):
    from builtin_interfaces.msg import Time
    return Time(sec=int(t), nanosec=int((t % 1) * 1e9))


@pytest.mark.parametrize("row", PICK_AND_PLACE, ids=lambda r: r.state)
def test_every_call_has_a_deadline_and_a_declared_client(row):
    clients = {c.name for c in component.clients}
    if row.operator != "choose":
        assert row.client in clients and row.deadline(None) > 0


def test_a_module_is_lost_only_when_the_others_are_heard_from_meanwhile():
    fake = Fake(_ok, state="approach")
    w, row, now = fake.local.watch, fake.local.rows["approach"], time.time()   # the modules' stamps' clock
    w.seen = {m: (fake.inputs[f"life_{m}"], now - 2 * watch.LOST_AFTER) for m in watch.MODULES}
    assert w.lost(fake, row) == ""          # all silent together: the supervisor heard nothing
    w.seen["gp"] = (fake.inputs["life_gp"], now)
    assert w.lost(fake, row) == "xarm"      # gp spoke since: xarm (first of the row's needs) is lost
    w.seen["xarm"] = (fake.inputs["life_xarm"], now)
    assert w.lost(fake, row) == "qarm"      # a motion needs qarm too


def test_a_task_waits_for_a_module_that_died_before_it_began_and_sends_once_it_is_back(monkeypatch):
    """xarm killed during a task, the next task sent before the supervisor heard its new process: the
    dead process's genom_state is the latest it has (a request would go to its lingering DDS endpoint
    and be lost, stop 24's fault test): the row waits for a newer process, at most COMEBACK_WAIT, then
    the module is lost and nothing is sent."""
    fake = Fake(_ok, state="approach")
    now = time.time()
    for m in watch.MODULES:
        fake.inputs[f"life_{m}"] = GenomState(module=m, stamp=_stamp(now), started=_stamp(now - 100))
    fake.inputs["life_xarm"] = GenomState(module="xarm", stamp=_stamp(now - 20), started=_stamp(now - 100))
    w, row = fake.local.watch, fake.local.rows["approach"]
    assert w.awaited(fake, row)
    assert stages.run(fake, fake.local, w) != stages.ETHER and "xarm" not in fake.sent   # waits, sends nothing
    fake.inputs["life_xarm"] = GenomState(module="xarm", stamp=_stamp(time.time()), started=_stamp(now - 5))
    assert not w.awaited(fake, row) and w.lost(fake, row) == ""                         # back: sent
    fake.inputs["life_xarm"] = GenomState(module="xarm", stamp=_stamp(now - 20), started=_stamp(now - 100))
    monkeypatch.setattr(watch, "COMEBACK_WAIT", 0.0)                                    # never back
    assert not w.awaited(fake, row) and w.lost(fake, row) == "xarm"


def test_a_module_restarted_after_a_call_was_sent_is_lost_with_that_call():
    """A call sent before the module's current process started is lost with the process it went to (gP
    killed while it plans its first grasps, respawned by `imap up` within LOST_AFTER: never silent long
    enough, and its task counters no proof; stop 24's CI ran into the deadline); one sent after is not,
    even when the supervisor hears the new process only after sending (slow discovery)."""
    fake = Fake(_ok, state="approach")
    w, row = fake.local.watch, fake.local.rows["approach"]
    sent = time.time()
    fake.inputs["life_qarm"] = GenomState(module="qarm", started=_stamp(sent - 300.0))
    assert w.lost(fake, row, sent) == ""
    fake.inputs["life_qarm"] = GenomState(module="qarm", started=_stamp(sent - 5.0))   # heard after the call,
    assert w.lost(fake, row, sent) == ""                                              # started before it
    fake.inputs["life_qarm"] = GenomState(module="qarm", started=_stamp(sent + 2.0))   # started after it
    assert w.lost(fake, row, sent) == "qarm"
    assert w.lost(fake, row, time.time() + 3.0) == ""   # a call sent to the new process is fine


def test_a_request_waits_restart_settle_for_a_module_respawned_since_the_last_task(monkeypatch):
    """xarm killed during a task, respawned before the next: the next task's watch (the node's memory of
    the processes it heard) holds the first request to the new process RESTART_SETTLE from when it was
    first heard (the dead process's DDS endpoints may still be matched, a reply to a client the server
    has not matched is dropped); a module heard for the first time (the graph starting) is not held."""
    clock = [1000.0]
    monkeypatch.setattr(watch.time, "monotonic", lambda: clock[0])
    heard = {}
    inputs = {"life_xarm": GenomState(module="xarm", started=_stamp(5000.0)),
              "life_qarm": GenomState(module="qarm", started=_stamp(5000.0))}
    a = SimpleNamespace(read=inputs.get)
    row = next(r for r in PICK_AND_PLACE if r.state == "approach")
    clients = {c.name: c.service.split("/")[1].strip("{}") for c in component.clients}
    first = watch.Watch(clients, {m: m for m in watch.MODULES}, heard)
    assert not first.starting(a, row)                          # the graph's first processes
    inputs["life_xarm"] = GenomState(module="xarm", started=_stamp(5100.0))   # respawned (started long ago:
    clock[0] += 30.0                                                          # heard late)
    second = watch.Watch(clients, {m: m for m in watch.MODULES}, heard)       # the next task
    assert second.starting(a, row)
    clock[0] += watch.RESTART_SETTLE / 2
    inputs["life_xarm"] = GenomState(module="xarm", started=_stamp(5100.0))
    assert second.starting(a, row)                             # the same new process: still settling
    clock[0] += watch.RESTART_SETTLE
    assert not second.starting(a, row)
    alone = watch.Watch(clients, {m: m for m in watch.MODULES})   # without the memory: first heard, not held
    assert not alone.starting(a, row)


def test_fixed_furniture_is_not_picked_nor_handed_over():
    """The fuzz test's pick-and-place of the kitchen table ran 40 s to imap::timeout: refused at once."""
    from genom import BadInput
    from imap_interfaces.srv import HandOver
    from imap_node import node

    world = Objects(objects=[ObjectModel(id="kitchen_table", fixed=True, support=True), ObjectModel(id="soup_can")])
    c = SimpleNamespace(req=PickAndPlace.Request(object_id="kitchen_table", support_id="living_table"),
                        read={"objects": world}.get)
    with pytest.raises(BadInput, match="kitchen_table is fixed furniture"):
        node.check(c)
    c.req = HandOver.Request(object_id="kitchen_table")
    with pytest.raises(BadInput, match="fixed furniture"):
        node.check_hand_over(c)
    c.req = PickAndPlace.Request(object_id="soup_can", support_id="living_table")
    node.check(c)
