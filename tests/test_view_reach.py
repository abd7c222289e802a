"""A view's whole-robot configuration (objmod_node.view_reach, thesis 5.2.3): the camera frame of the
configuration found is the view asked for (up to its roll about the optical axis), collision-free by
an independent coal check of the robot against the table; the base turns within its heading range."""
import numpy as np
import trimesh

from imap_robots import load
from imap_robots.scene import Scene
from objmod_node import view_reach, views


def test_the_camera_frame_of_the_configuration_is_the_view_and_the_robot_is_clear():
    import coal
    from imap_robots import collision
    robot = load("gripper3")
    table = trimesh.creation.box((0.8, 0.8, 0.72))
    pose = np.eye(4)
    pose[:3, 3] = (1.4, 0.0, 0.36)
    scene = Scene(robot, [("table", np.asarray(table.vertices), np.asarray(table.faces), pose)])
    target = np.array([1.15, -0.2, 0.76])
    look = views.look_at(target + [-0.3, 0.0, 0.34], target)
    q, view = view_reach.view_configuration(robot, scene, look, robot.neutral(), target, np.random.default_rng(0))
    np.testing.assert_allclose(robot.frame_pose(q, "camera"), view, atol=1e-6)
    np.testing.assert_allclose(view[:3, 2], look[:3, 2], atol=1e-9)          # the same optical axis
    np.testing.assert_allclose(view[:3, 3], look[:3, 3], atol=1e-9)
    # independent check: every robot geometry against the table's box, with coal directly
    data = robot.data()
    collision.place_geometries(robot, q, data)
    box = coal.Box(0.8, 0.8, 0.72)
    for k, g in enumerate(robot.geom.geometryObjects):
        res = coal.CollisionResult()
        coal.collide(g.geometry, collision.pin_to_coal(data.geom.oMg[k]), box, collision.transform(pose),
                     coal.CollisionRequest(), res)
        assert not res.isCollision(), g.name



def test_the_base_turns_within_its_heading_range():
    """imap_robots.base.turn_drive_turn (qarm, xarm and gP's motion checks follow it): views around a
    table wound the heading up; a turn that would pass +-2 pi is made the other way round."""
    from imap_robots.base import HEADING_LIMIT, turn_drive_turn
    for start, goal in [((0, 0, 6.2), (1, 0.5, 0.3)), ((0, 0, -6.2), (-1, -0.5, -0.4)), ((0, 0, 6.0), (0, 0, -2.9))]:
        poses = np.array(turn_drive_turn(start, goal))
        assert np.all(np.abs(poses[:, 2]) <= HEADING_LIMIT), poses
        assert np.isclose(np.cos(poses[-1, 2] - goal[2]), 1.0) and np.allclose(poses[-1, :2], goal[:2])
    poses = np.array(turn_drive_turn((0, 0, 0.1), (1, 0, 0.2)))   # nowhere near the limit: as before
    np.testing.assert_allclose(poses[:, 2], [0.1, 0.0, 0.0, 0.2], atol=1e-12)
