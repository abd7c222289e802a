"""gP with two robots (graphs/handover.yaml's qarm, qarm2): a request plans for the robot it names,
the other robot is an obstacle of its plans, and /gp/exchange_configurations (EC_op) gives exchange
configurations of IGP_op's two grasps that close both chains at the object; bad requests are refused."""
from __future__ import annotations

import os

import numpy as np
import pytest
import yaml

from helpers import Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pytestmark = pytest.mark.timeout(900)   # graphs of 4 to 9 processes and whole tasks on a loaded machine
UP_WAIT = 300.0


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    with open(os.path.join(ROOT, "graphs", "handover.yaml")) as f:
        mods = yaml.safe_load(f)["modules"]
    path = tmp_path_factory.mktemp("graph") / "two_robots.yaml"
    path.write_text(yaml.safe_dump({"modules": {k: mods[k] for k in ("qarm", "qarm2", "gp", "objmod")}}))
    with Graph(str(path), "--timeout", str(UP_WAIT), timeout=UP_WAIT) as g:
        yield g


def _q(robot, state):
    from genom import convert
    return convert.configuration(robot, state)


def test_each_robot_plans_from_its_own_state_and_the_other_is_an_obstacle(graph, client):
    from sensor_msgs.msg import JointState
    from imap_interfaces.srv import PlanPath
    from imap_robots import load

    robot = load("gripper3")
    q2 = _q(robot, client.latest(JointState, "/qarm2/state", timeout=60))
    np.testing.assert_allclose(q2[robot.base_idx], (1.3, 1.5, 3.1416), atol=1e-6)   # the scene's start
    goal = JointState(name=["base_x", "base_y"], position=[float(q2[0]), float(q2[1]) - 0.4])   # clear of the tables
    reply = client.call(PlanPath, "/gp/plan_path", timeout=120, robot="qarm2", goal=goal, seed=1)
    assert reply.success, reply.detail
    first = dict(zip(reply.path.joint_names, reply.path.points[0].positions))
    assert abs(first["base_x"] - q2[0]) < 1e-6 and abs(first["base_y"] - q2[1]) < 1e-6   # from qarm2's state
    # robot 1 may not drive into robot 2
    into = JointState(name=["base_x", "base_y"], position=[float(q2[0]), float(q2[1]) - 0.3])
    reply = client.call(PlanPath, "/gp/plan_path", timeout=120, goal=into, seed=1)
    assert not reply.success and reply.exception == "gp::goal_in_collision", (reply.exception, reply.detail)
    assert "qarm2:" in reply.detail
    bad = client.call(PlanPath, "/gp/plan_path", timeout=30, robot="qarm7", goal=goal)
    assert not bad.success and bad.exception == "genom::bad_input"


def test_exchange_configurations_close_both_chains_at_the_object(graph, client):
    from genom import convert
    from imap_interfaces.srv import ExchangeConfigurations, PlanDoubleGrasp
    from imap_robots import load

    robot = load("gripper3")
    pair = client.call(PlanDoubleGrasp, "/gp/plan_double_grasp", timeout=200, object_id="soup_can", seed=1)
    assert pair.success, pair.detail
    assert set(pair.first.configuration.name) == set(robot.finger_names)   # the hand's joints at the grasp
    reply = client.call(ExchangeConfigurations, "/gp/exchange_configurations", timeout=200, object_id="soup_can",
                        first=pair.first, second=pair.second, giver="qarm", receiver="qarm2", seed=1, keep=5)
    assert reply.success, reply.detail
    assert 1 <= len(reply.configurations) <= 5 and reply.counts.valid + reply.counts.from_roadmap >= 1
    costs = [c.cost for c in reply.configurations]
    assert costs == sorted(costs)
    from imap_interfaces.msg import Objects
    can = next(o for o in client.latest(Objects, "/objmod/objects", timeout=60).objects if o.id == "soup_can")
    at_rest = convert.pose_matrix(can.pose)
    for c in reply.configurations:
        obj = convert.pose_matrix(c.object_pose)
        for q_msg, grasp in ((c.giver, pair.first), (c.receiver, pair.second)):
            in_object = np.linalg.inv(at_rest) @ convert.pose_matrix(grasp.grasp_frame)
            tool = robot.frame_pose(_q(robot, q_msg), "tool")
            assert np.linalg.norm(tool[:3, 3] - (obj @ in_object)[:3, 3]) < 1e-3
            assert np.abs(tool[:3, :3] - (obj @ in_object)[:3, :3]).max() < 1e-3
    again = client.call(ExchangeConfigurations, "/gp/exchange_configurations", timeout=200, object_id="soup_can",
                        first=pair.first, second=pair.second, seed=2, keep=5)
    assert again.success and again.counts.from_roadmap >= 1      # the scene's roadmap (Fig. 2.8)
    same = client.call(ExchangeConfigurations, "/gp/exchange_configurations", timeout=30, object_id="soup_can",
                       first=pair.first, second=pair.second, giver="qarm2", receiver="qarm2")
    assert not same.success and same.exception == "genom::bad_input"
    # a receiver out of reach (gp::no_exchange with the counts): test_exchange_op.py, on a world without a roadmap
