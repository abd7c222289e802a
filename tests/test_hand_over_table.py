"""The hand-over machine (thesis 2.4, Fig. 2.6; imap_node.hand_over) on the stage runner, without ROS:
scripted replies stand in for the modules. Robot-to-robot: the giver's modules then the receiver's, the
receiver attached before the giver lets go; no double grasp: the pick-and-place fallback onto the
support nearest the receiver; a lost module stops both robots."""
from __future__ import annotations

import time

from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from imap_interfaces.msg import ExchangeConfiguration, Grasp, Placement
from imap_interfaces.srv import HandOver
from imap_node import fsm, stages, watch
from imap_node.hand_over import HAND_OVER, HandTask, rows
from imap_node.node import CLIENTS
from test_supervisor_stages import Fake, _pose

GIVER = ["double_grasp", "giver_grasp", "exchange", "g_transit", "g_approach", "g_close", "g_attach", "g_transfer",
         "g_carry"]
MEET = ["r_transit", "r_approach", "r_close", "r_attach", "g_open", "g_detach", "g_retreat", "g_leave", "may_carry"]
CARRY = ["on_support", "r_placements", "r_compatibility", "r_transfer", "r_carry", "r_open", "r_detach", "r_retreat",
         "r_leave"]


class HandFake(Fake):
    def __init__(self, answer, giver="qarm", receiver="qarm2", support_id="kitchen_table"):
        super().__init__(answer)
        can = self.inputs["objects"].objects[0]
        target = _pose(0.0, 1.75, 0.77) if support_id else _pose(0.0, 0.0, 0.0)
        self.rep = HandOver.Response()
        self.local.rows, self.local.state = stages.table(rows(giver, receiver)), "double_grasp"
        self.local.t = HandTask("can", "gripper3", 1, support_id, target, can.pose, giver=giver, receiver=receiver,
                                carry=bool(support_id))
        self.local.t.receiver_xy = (0.3, 1.5)


def _ok(fake, client, req):
    srv = next(c.type for c in CLIENTS if c.name == client)
    reply = srv.Response(success=True)
    can = fake.inputs["objects"].objects[0]
    if client == "IGP_op":
        reply.first, reply.second = Grasp(object_id="can", quality=1.0), Grasp(object_id="can", quality=2.0)
    elif client == "EC_op":
        reply.configurations = [ExchangeConfiguration(giver=JointState(name=["j1"], position=[0.1]),
                                                      receiver=JointState(name=["j1"], position=[0.2]))] * 2
    elif client == "SP_op":
        reply.placements = [Placement(pose=_pose(0.1, 1.8, 0.77))]
    elif client == "SG_op":
        reply.grasps = [Grasp(object_id="can")]
    elif client == "PP_op":
        reply.path = JointTrajectory(joint_names=["j1"], points=[JointTrajectoryPoint(positions=[0.0])])
    elif client == "attach":
        can.held_by.append(req.robot or "qarm")
        can.attached = True
    elif client == "detach":
        can.held_by = [r for r in can.held_by if req.robot and r != req.robot]
        can.attached = bool(can.held_by)
    fake.requests.append((client, req))
    return reply


def _refused(fake, client, req, exception):
    """`client`'s reply failing with `exception` (the request recorded as sent)."""
    fake.requests.append((client, req))
    return next(c.type for c in CLIENTS if c.name == client).Response(success=False, exception=exception)


def _refusing(client: str, exception: str, when=lambda fake, req: True):
    """An answer that refuses `client`'s requests for which `when(fake, req)` holds, and grants the others."""
    def answer(fake, c, req):
        return _refused(fake, c, req, exception) if c == client and when(fake, req) else _ok(fake, c, req)
    return answer


def _to_human(answer=_ok):
    fake = HandFake(answer, receiver="human", support_id="")
    fake.local.t.human_pose = _pose(2.3, 1.0, 0.0)
    fake.local.t.receiver_xy = (2.3, 1.0)
    return fake


def _run(fake):
    fake.requests = []
    return fake.run()


def test_robot_to_robot_runs_each_robot_s_rows_on_its_own_modules_and_the_giver_lets_go_last():
    fake = HandFake(_ok)
    assert _run(fake) == (None, "")
    assert fake.states == GIVER + MEET + CARRY
    sent = [c for c, _ in fake.requests]
    assert sent.count("xarm") == 3 and sent.count("xarm2") == 3            # approach, carry, leave each
    assert sent.index("close2") > sent.index("close") and "open2" in sent and "close" in sent
    attaches = [(c, r.robot) for c, r in fake.requests if c in ("attach", "detach")]
    assert attaches == [("attach", "qarm"), ("attach", "qarm2"), ("detach", "qarm"), ("detach", "qarm2")]
    robots = [r.robot for c, r in fake.requests if c in ("PP_op", "CT_op")]
    assert robots == ["qarm", "qarm", "qarm", "qarm2", "qarm", "qarm2", "qarm2", "qarm2"]
    # the receiver's transit goes to the exchange configuration's receiver, the giver's transfer to its giver
    pp = [r for c, r in fake.requests if c == "PP_op"]
    assert pp[1].holding == "can" and pp[1].goal.position[0] == 0.1 and pp[2].goal.position[0] == 0.2
    assert not fake.local.t.fallback


def test_a_grasp_that_cannot_pick_it_where_it_rests_goes_to_the_receiver():
    fake = HandFake(_refusing("CT_op", "gp::incompatible",
                              lambda fake, req: req.grasp.quality == 1.0 and req.robot == "qarm"))
    assert _run(fake) == (None, "")
    assert fake.states[:5] == ["double_grasp", "giver_grasp", "swap_grasps", "giver_grasp", "exchange"]
    ec = next(r for c, r in fake.requests if c == "EC_op")
    assert ec.first.quality == 2.0 and ec.second.quality == 1.0   # the giver holds it with the second


def test_a_pair_neither_grasp_of_which_picks_it_where_it_rests_is_planned_again_with_the_next_seed():
    fake = HandFake(_refusing("CT_op", "gp::incompatible",     # the first pair: neither grasp
                              lambda fake, req: req.robot == "qarm" and req.seed == 1))
    assert _run(fake) == (None, "")
    assert fake.states[:8] == ["double_grasp", "giver_grasp", "swap_grasps", "giver_grasp", "swap_grasps",
                               "another_pair", "double_grasp", "giver_grasp"]
    assert [r.seed for c, r in fake.requests if c == "IGP_op"] == [1, 2]
    ec = next(r for c, r in fake.requests if c == "EC_op")
    assert ec.first.quality == 1.0 and not fake.local.t.swapped and not fake.local.t.fallback   # the new pair as planned


def test_a_pair_with_no_exchange_configuration_is_planned_again_before_the_fallback():
    fake = HandFake(_refusing("EC_op", "gp::no_exchange", lambda fake, req: req.seed == 1))
    assert _run(fake) == (None, "")
    assert fake.states[:6] == ["double_grasp", "giver_grasp", "exchange", "another_pair", "double_grasp",
                               "giver_grasp"]
    assert [r.seed for c, r in fake.requests if c == "EC_op"] == [1, 2] and not fake.local.t.fallback


def test_after_replans_pairs_no_grasp_picks_it_the_fallback_places_it():
    from imap_node.hand_over import REPLANS

    fake = HandFake(_refusing("CT_op", "gp::incompatible", lambda fake, req: req.robot == "qarm"
                              and req.grasp.object_id == "can" and not fake.local.t.fallback))
    _run(fake)
    assert [c for c, _ in fake.requests].count("IGP_op") == REPLANS + 1
    i = fake.states.index("fallback")
    assert fake.states[i - 1] == "another_pair" and fake.local.t.fallback


def test_a_placement_the_receiver_cannot_hold_it_at_is_followed_by_the_next():
    def answer(fake, client, req):
        if client == "SP_op":
            fake.requests.append((client, req))
            return next(c.type for c in CLIENTS if c.name == client).Response(
                success=True, placements=[Placement(pose=_pose(0.1, 1.8, 0.77)), Placement(pose=_pose(0.2, 1.8, 0.77))])
        if client == "CT_op" and req.robot == "qarm2" and req.target.position.x == 0.1:
            return next(c.type for c in CLIENTS if c.name == client).Response(success=False,
                                                                              exception="gp::incompatible")
        return _ok(fake, client, req)
    fake = HandFake(answer)
    assert _run(fake) == (None, "")
    assert "r_next_spot" in fake.states and fake.local.t.target.position.x == 0.2


def test_without_a_target_the_receiver_keeps_it():
    fake = HandFake(_ok, support_id="")
    assert _run(fake) == (None, "")
    assert fake.states == GIVER + MEET
    assert fake.local.t.holders() == ["qarm2"]


def test_robot_2_gives_to_robot_1_with_the_modules_swapped():
    fake = HandFake(_ok, giver="qarm2", receiver="qarm", support_id="")
    assert _run(fake) == (None, "")
    sent = [c for c, _ in fake.requests]
    assert sent.index("close2") < sent.index("close") and sent.index("open2") > sent.index("close")


def test_no_double_grasp_falls_back_to_pick_and_place_onto_the_support_nearest_the_receiver():
    def answer(fake, client, req):
        if client == "IGP_op":
            fake.requests.append((client, req))
            srv = next(c.type for c in CLIENTS if c.name == client)
            return srv.Response(success=False, exception="gp::no_double_grasp", detail="too small for two hands")
        return _ok(fake, client, req)
    fake = HandFake(answer)
    assert _run(fake) == (None, "")
    assert fake.states[:3] == ["double_grasp", "fallback", "placements"]
    assert fake.local.t.fallback and fake.local.t.support_id == "kitchen_table"   # nearest (0.3, 1.5)
    assert "xarm2" not in [c for c, _ in fake.requests]
    assert fake.states[-1] == "leave"


def test_a_module_lost_during_the_exchange_stops_both_robots(monkeypatch):
    monkeypatch.setattr(watch, "LOST_AFTER", 0.05)

    def answer(fake, client, req):
        return None if client == "xarm2" else _ok(fake, client, req)   # xarm2 never replies: it died
    fake = HandFake(answer)
    fake.local.watch.seen = {m: (fake.inputs[f"life_{m}"], time.time() + (m != "xarm2") * 1e6)
                             for m in watch.MODULES}   # only xarm2 falls silent
    fake.requests = []
    name, detail = fake.run(periods=10**7)
    assert name == "imap::module_lost" and "xarm2 was lost during /xarm2/track_path" in detail
    assert fake.states[-3:] == ["r_approach", "halt", "halt_2"]
    assert fake.sent[-2:] == ["stop", "stop2"]
    assert "can is held by qarm" in detail


def test_the_table_is_closed_and_printed_by_imap_fsm():
    table = stages.table(HAND_OVER)
    for r in HAND_OVER:
        for nxt in (r.on_true, r.on_false):
            assert stages.is_terminal(nxt) or nxt in table, (r.state, nxt)
        assert r.client == "" or (r.client in {c.name for c in CLIENTS} and r.deadline is not None), r.state
    text = fsm.render("hand_over")
    assert "Fig. 2.6" in text and "/xarm2/track_path" in text and "/gp/exchange_configurations" in text
    assert {"xarm2", "fingm2", "qarm2"} <= set(watch.MODULES)


def test_the_request_is_checked_before_anything_moves():
    import pytest
    from types import SimpleNamespace

    from genom import GenomError
    from imap_node.node import check_hand_over

    def check(**fields):
        check_hand_over(SimpleNamespace(req=HandOver.Request(**fields), read=lambda name: None))

    check(object_id="can")                                       # qarm -> qarm2 by default
    check(object_id="can", giver="qarm2", receiver="qarm", support_id="kitchen_table")
    for bad in (dict(), dict(object_id="can", receiver="qarm"), dict(object_id="can", giver="qarm3"),
                dict(object_id="can", receiver="human", support_id="kitchen_table"),   # the human keeps it
                dict(object_id="can", target=_pose(1.0, 1.0, 1.0))):
        if "target" in bad:
            bad["target"].orientation.w = 2.0                    # not a unit quaternion
        with pytest.raises(GenomError) as e:
            check(**bad)
        assert e.value.name == "genom::bad_input", bad


def test_to_the_human_the_giver_holds_it_until_the_human_took_it_then_lets_go():
    fake = _to_human()
    assert _run(fake) == (None, "")
    assert fake.states == GIVER + ["h_receive", "h_attach", "g_open", "g_detach", "g_retreat", "g_leave"]
    sent = [c for c, _ in fake.requests]
    assert not {"xarm2", "close2", "open2", "stop2"} & set(sent)
    igp = next(r for c, r in fake.requests if c == "IGP_op")
    ec = next(r for c, r in fake.requests if c == "EC_op")
    assert igp.second_end_effector == "human_hand" and ec.receiver == "human" and ec.human.position.x == 2.3
    assert ec.radius == 2.0                                                 # the robot goes to the human
    receive = next(r for c, r in fake.requests if c == "receive")
    assert receive.id == "can"
    attaches = [(c, r.robot) for c, r in fake.requests if c in ("attach", "detach")]
    assert attaches == [("attach", "qarm"), ("attach", "human"), ("detach", "qarm")]
    assert sent.index("receive") < sent.index("open")                     # released after the take
    assert fake.local.t.holders() == ["human"]


def test_not_taken_by_the_human_ends_with_the_giver_holding_it():
    fake = _to_human(_refusing("receive", "human::not_taken"))
    name, detail = _run(fake)
    assert name == "imap::not_taken" and "can is held by qarm" in detail
    assert "open" not in [c for c, _ in fake.requests]


def test_the_human_receiver_table_is_closed():
    machine = rows("qarm", "human")
    table = stages.table(machine)
    for r in machine:
        for nxt in (r.on_true, r.on_false):
            assert stages.is_terminal(nxt) or nxt in table, (r.state, nxt)
        assert r.client == "" or (r.client in {c.name for c in CLIENTS} and r.deadline is not None), r.state
    assert "/human/receive" in fsm.render("hand_over_human") and "human" in watch.MODULES


def test_to_the_human_a_giver_grasp_that_cannot_pick_it_asks_igp_op_for_another_pair():
    fake = _to_human(_refusing("CT_op", "gp::incompatible", lambda fake, req: req.seed == 1))
    assert _run(fake) == (None, "")
    assert fake.states[:5] == ["double_grasp", "giver_grasp", "swap_grasps", "double_grasp", "giver_grasp"]
    seeds = [r.seed for c, r in fake.requests if c == "IGP_op"]
    assert seeds == [1, 2] and fake.local.t.holders() == ["human"]
