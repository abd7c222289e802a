"""/gp/regrasp (RG_op) across processes, on scenes/regrasp.yaml: the box lying on its narrow side
must stand in the cubby, which only a grasp from the front reaches -- a grasp that comes from below
with the box as it lies. Steps checked independently (coal, dense_check); refusals."""
import os

import numpy as np
import pytest
from geometry_msgs.msg import Point, Pose, Quaternion
from scipy.spatial.transform import Rotation

from dense_check import Independent
from helpers import Graph
from imap_interfaces.msg import Objects
from imap_interfaces.srv import Regrasp
from genom import convert
from imap_robots import load

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def regrasp_graph():
    with Graph(os.path.join(ROOT, "graphs", "imap.yaml"), "-p", "objmod.scene:=scenes/regrasp.yaml",
               timeout=90) as g:
        yield g


def pose_msg(xyz, rpy) -> Pose:
    x, y, z, w = Rotation.from_euler("xyz", rpy).as_quat()
    return Pose(position=Point(x=xyz[0], y=xyz[1], z=xyz[2]), orientation=Quaternion(x=x, y=y, z=z, w=w))


STANDING = pose_msg((0.92, -0.35, 0.82), (0, 0, np.pi / 2))      # in the cubby, its 5 cm width across
FLAT = pose_msg((0.92, -0.35, 0.7455), (0, -np.pi / 2, 0))     # lying flat in it: the 5 cm upright


def objects(client):
    return {o.id: o for o in client.latest(Objects, "/objmod/objects").objects}


def test_the_box_is_put_down_once_and_grasped_again_to_stand_in_the_cubby(regrasp_graph, client):
    robot = load("gripper3")
    world = objects(client)
    start = convert.pose_matrix(world["box"].pose)
    reply = client.call(Regrasp, "/gp/regrasp", object_id="box", target=STANDING, seed=0, time_budget=200.0,
                        timeout=300)
    assert reply.success, (reply.exception, reply.detail)
    assert len(reply.steps) == 2                                   # exactly one intermediate placement
    assert reply.placements * reply.grasps > reply.nodes_explored >= reply.nodes_valid >= 4 and reply.edges
    np.testing.assert_allclose(convert.pose_matrix(reply.steps[-1].placement), convert.pose_matrix(STANDING),
                               atol=1e-6)
    fixed = [(o.id, *convert.mesh_arrays(o.mesh), convert.pose_matrix(o.pose)) for o in world.values() if o.fixed]
    v, f = convert.mesh_arrays(world["box"].mesh)
    picked_at, grasps = start, []
    for step in reply.steps:
        assert step.support_id == "table" and step.release_height > 0
        frame = convert.pose_matrix(step.grasp.grasp_frame)
        in_object = np.linalg.inv(picked_at) @ frame                 # the grasp in the object frame
        grasp_q = convert.configuration(robot, step.grasp_configuration)
        release_q = convert.configuration(robot, step.release_configuration)
        np.testing.assert_allclose(robot.frame_pose(grasp_q), picked_at @ in_object, atol=1e-3)
        placed = convert.pose_matrix(step.placement)
        placed[2, 3] += step.release_height
        np.testing.assert_allclose(robot.frame_pose(release_q), placed @ in_object, atol=1e-3)
        assert not Independent(robot, fixed).collisions(grasp_q)
        assert not Independent(robot, fixed, ("box", v, f, np.linalg.inv(in_object))).collisions(release_q)
        grasps.append(in_object)
        picked_at = convert.pose_matrix(step.placement)
    # the second grasp comes from the front (the tool's Z along +x in the cubby), the first cannot
    assert (convert.pose_matrix(STANDING) @ grasps[1])[:3, 2] @ (1, 0, 0) > 0.9
    assert (start @ grasps[1])[2, 2] > 0.5                          # ...it came from below at the start
    assert not np.allclose(grasps[0], grasps[1], atol=1e-6)
    np.testing.assert_allclose(convert.pose_matrix(objects(client)["box"].pose), start, atol=1e-9)  # RG_op plans only


def test_no_regrasp_path_is_refused_and_the_box_stays(regrasp_graph, client):
    start = objects(client)["box"].pose
    reply = client.call(Regrasp, "/gp/regrasp", object_id="box", target=FLAT, seed=0, time_budget=200.0, timeout=300)
    assert not reply.success and reply.exception == "gp::no_regrasp", (reply.exception, reply.detail)
    assert "nodes explored" in reply.detail and "edges" in reply.detail and not reply.steps
    assert reply.nodes_explored > 0 and reply.nodes_valid >= 1        # the box where it is can be held
    assert objects(client)["box"].pose == start


def test_bad_regrasp_requests_are_refused(regrasp_graph, client):
    cases = [(dict(object_id="ghost", target=STANDING), "gp::unknown_object"),
             (dict(object_id="box", support_id="sofa"), "gp::unknown_support"),
             (dict(object_id="box"), "genom::bad_input"),                              # no goal
             (dict(object_id="box", target=pose_msg((0.0, 0.0, 0.1), (0, 0, 0))), "genom::bad_input"),  # on no support
             (dict(object_id="box", target=Pose(orientation=Quaternion(x=0.5, w=0.5))), "genom::bad_input"),
             (dict(object_id="box", target=STANDING, end_effector="claw"), "genom::bad_input")]
    for fields, exception in cases:
        reply = client.call(Regrasp, "/gp/regrasp", timeout=60, **fields)
        assert not reply.success and reply.exception == exception, (fields, reply.exception, reply.detail)
        assert reply.detail
