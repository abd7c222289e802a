"""GP_op with plan_approach (issue 5): the best grasp of an ObjMod object and the approach path from
the robot's current configuration, ending with a straight approach along the grasp frame's Z."""
from __future__ import annotations

import os

import numpy as np

from helpers import ClientNode, Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_plan_grasp_with_approach_starts_at_the_robot_and_ends_straight_along_the_grasp_axis():
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory

    from imap_interfaces.srv import PlanGrasp
    from imap_robots import load, mesh_msg

    robot = load("gripper3")
    with Graph(os.path.join(ROOT, "graphs", "imap.yaml")):
        client = ClientNode()
        try:
            current = np.array(client.latest(JointState, "/qarm/state").position)
            reply = client.call(PlanGrasp, "/gp/plan_grasp", timeout=120, object_id="soup_can",
                                plan_approach=True, seed=2)
            assert reply.success, (reply.exception, reply.detail)
            path = np.array([p.positions for p in reply.approach.points])
            assert list(reply.approach.joint_names) == list(robot.names) and len(path) >= 3
            assert np.abs(path[0] - current).max() < 1e-9          # from where the robot is
            grasp_q = np.array(reply.grasp.configuration.position)
            no_fingers = np.setdiff1d(np.arange(robot.model.nq), robot.finger_idx)
            assert np.abs(path[-1][no_fingers] - grasp_q[no_fingers]).max() < 1e-9   # to the grasp
            assert (path[-1][robot.finger_idx] >= grasp_q[robot.finger_idx] - 1e-9).all()  # fingers not closed yet
            frame = mesh_msg.pose_matrix(reply.grasp.grasp_frame)
            tips = np.array([robot.frame_pose(q, "tool")[:3, 3] for q in path[-6:]])
            rel = tips - frame[:3, 3]
            along = rel @ frame[:3, 2]
            assert (np.diff(along) > 0).all() and along[0] < -0.03         # moving in along +Z
            off_axis = np.linalg.norm(rel - along[:, None] * frame[:3, 2], axis=1)
            assert off_axis.max() < 2e-3, off_axis
            poster = client.latest(JointTrajectory, "/gp/path")
            assert len(poster.points) == len(path)
        finally:
            client.close()
