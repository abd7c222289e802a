"""gP's EC_op adapter (gp_node.exchange_op) and its robots (gp_node.robots), without ROS: a context
stands in for the module (the objects poster, both robots' state posters). The reply's exchange
configurations close both chains at the object (FK within 1 mm), a receiver out of reach is
gp::no_exchange with the counts, and the other robot is an obstacle of a request's plans."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import trimesh
from sensor_msgs.msg import JointState

from genom import GenomError, convert
from imap_interfaces.msg import ObjectModel, Objects
from imap_interfaces.srv import ExchangeConfigurations
from gp_node import exchange_op, robots
from gp_node.double_grasp import plan_double
from gp_node.msgs import grasp_msg
from gp_node.planner import ObjectModel as Model
from gp_node.reach import finger_joints
from gp_node.world import WorldModel
from imap_robots import load

ROBOT = load("gripper3")


def _state(base):
    q = ROBOT.neutral()
    q[ROBOT.base_idx] = base
    return convert.joint_state(ROBOT, q)


class Context:
    def __init__(self, objects, states, req):
        self.inputs = {"objects": objects, **states}
        self.params = SimpleNamespace(qarm="qarm", qarm2="qarm2", objmod="objmod")
        self.ids, self.req, self.rep = SimpleNamespace(world=WorldModel()), req, ExchangeConfigurations.Response()

    def read(self, name):
        return self.inputs.get(name)

    expect = read   # the kit's context waits for an input a request needs: here every input is there or never comes


@pytest.fixture(scope="module")
def bar():
    mesh = trimesh.creation.box((0.04, 0.04, 0.30))
    pose = np.eye(4)
    pose[:3, 3] = (1.0, 0.0, 1.0)
    first, second, *_ = plan_double(ROBOT, ROBOT, Model.build(mesh), pose)
    grasps = []
    for g in (first, second):
        msg = grasp_msg(ROBOT, "bar", g, True)
        msg.configuration = JointState(name=list(ROBOT.finger_names), position=list(finger_joints(ROBOT, g.fingers)))
        grasps.append(msg)
    obj = ObjectModel(id="bar", mesh=convert.mesh_msg(mesh.vertices, mesh.faces), pose=convert.pose_msg(pose))
    return Objects(objects=[obj]), grasps, pose


def test_the_reply_closes_both_chains_at_the_object(bar):
    objects, (first, second), at_rest = bar
    req = ExchangeConfigurations.Request(object_id="bar", first=first, second=second, seed=1, keep=4)
    a = Context(objects, {"state": _state((0.0, 0.0, 0.0)), "state2": _state((2.0, 0.0, np.pi))}, req)
    exchange_op.check(a)
    exchange_op.exchange_configurations(a)
    assert 1 <= len(a.rep.configurations) <= 4 and a.rep.counts.valid >= 1
    for c in a.rep.configurations:
        obj = convert.pose_matrix(c.object_pose)
        for q_msg, grasp in ((c.giver, first), (c.receiver, second)):
            want = obj @ np.linalg.inv(at_rest) @ convert.pose_matrix(grasp.grasp_frame)
            tool = ROBOT.frame_pose(convert.configuration(ROBOT, q_msg), "tool")
            assert np.linalg.norm(tool[:3, 3] - want[:3, 3]) < 1e-3 and np.abs(tool[:3, :3] - want[:3, :3]).max() < 1e-3
        np.testing.assert_allclose(convert.pose_matrix(c.receiver_hand)[:3, 3], tool[:3, 3], atol=1e-3)
    again = Context(objects, a.inputs, req)
    again.ids = a.ids
    exchange_op.exchange_configurations(again)
    assert again.rep.counts.from_roadmap >= 1        # the scene's roadmap answers first (Fig. 2.8)


def test_a_receiver_out_of_reach_is_no_exchange_with_the_counts(bar):
    objects, (first, second), _ = bar
    req = ExchangeConfigurations.Request(object_id="bar", first=first, second=second, radius=0.5, seed=1)
    a = Context(objects, {"state": _state((0.0, 0.0, 0.0)), "state2": _state((9.0, 0.0, np.pi))}, req)
    with pytest.raises(GenomError) as e:
        exchange_op.exchange_configurations(a)
    assert e.value.name == "gp::no_exchange" and a.rep.counts.sampled > 0
    assert a.rep.counts.outside_workspaces == a.rep.counts.sampled


@pytest.mark.parametrize("fields", [dict(object_id=""), dict(object_id="bar", giver="qarm2", receiver="qarm2"),
                                    dict(object_id="bar", receiver="qarm9"), dict(object_id="bar", radius=-1.0),
                                    dict(object_id="bar", giver="human")])
def test_bad_requests_are_refused(fields):
    a = Context(None, {}, ExchangeConfigurations.Request(**fields))
    with pytest.raises(GenomError) as e:
        exchange_op.check(a)
    assert e.value.name == "genom::bad_input"


def test_the_other_robot_is_an_obstacle_of_each_robot_s_requests():
    a = Context(None, {"state": _state((0.0, 0.0, 0.0)), "state2": _state((2.0, 1.0, np.pi))},
                SimpleNamespace(robot="qarm2"))
    assert robots.state(a, "qarm2") is a.inputs["state2"] and robots.state(a, "") is a.inputs["state"]
    others = robots.others(a, "qarm2")                     # robot 1, for robot 2's plans
    assert others and all(k.startswith("qarm:") for k in others)
    near = min(np.linalg.norm(o.pose[:2, 3]) for o in others.values())
    assert near < 0.3                                      # robot 1's base, at the origin
    assert all(k.startswith("qarm2:") for k in robots.others(a, ""))
    with pytest.raises(GenomError):
        robots.named(a, "qarm3")


def test_plan_path_of_robot_1_may_not_drive_into_robot_2_and_robot_2_plans_from_its_own_state():
    """gP's plan_path codel (gp_node.codels) with both robots' states: the other robot is an obstacle."""
    from imap_interfaces.srv import PlanPath
    from gp_node import codels as gp
    from gp_node.path_planning import PathError

    states = {"state": _state((0.0, 0.0, 0.0)), "state2": _state((2.0, 0.0, np.pi))}
    into = JointState(name=["base_x", "base_y"], position=[1.8, 0.0])
    a = Context(Objects(), states, PlanPath.Request(goal=into, seed=1, time_budget=5.0))
    a.write, a.rep = (lambda *_: None), PlanPath.Response()
    with pytest.raises(PathError) as e:   # a NamedError: the kit replies with it
        gp.plan_path(a)
    assert e.value.name == "gp::goal_in_collision" and "qarm2:" in e.value.detail
    away = JointState(name=["base_x", "base_y"], position=[2.6, 0.0])
    a.req = PlanPath.Request(goal=away, robot="qarm2", seed=1, time_budget=5.0)
    gp.plan_path(a)
    first = dict(zip(a.rep.path.joint_names, a.rep.path.points[0].positions))
    last = dict(zip(a.rep.path.joint_names, a.rep.path.points[-1].positions))
    assert abs(first["base_x"] - 2.0) < 1e-6 and abs(last["base_x"] - 2.6) < 1e-6   # from qarm2's state
