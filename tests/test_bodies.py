"""Another robot as obstacles (imap_robots.bodies): each link's mesh contains the link's own coal
shape, and a robot in a Scene collides with the other robot's meshes where their links meet."""
import coal
import numpy as np
import trimesh

from imap_robots import collision, load
from imap_robots.bodies import link_obstacles
from imap_robots.scene import Scene


def test_link_meshes_contain_the_links():
    robot = load("gripper3")
    q = robot.neutral()
    q[robot.base_idx] = (0.5, -0.3, 0.7)
    data = robot.data()
    collision.place_geometries(robot, q, data)
    rng = np.random.default_rng(0)
    obstacles = link_obstacles(robot, q, "qarm2")
    assert len(obstacles) == len(robot.geom.geometryObjects)
    for (name, v, f, pose), g, placed in zip(obstacles, robot.geom.geometryObjects, data.geom.oMg):
        assert name == f"qarm2:{g.name}"
        np.testing.assert_allclose(pose, placed.homogeneous, atol=1e-12)
        mesh = trimesh.Trimesh(v, f)
        assert mesh.is_watertight and mesh.is_convex
        # points of the true shape's surface (coal's support in random directions) lie inside the mesh
        g.geometry.computeLocalAABB()
        for d in rng.normal(size=(20, 3)):
            far = np.asarray(g.geometry.aabb_center) + 10.0 * d / np.linalg.norm(d)
            req, res = coal.DistanceRequest(), coal.DistanceResult()
            coal.distance(g.geometry, coal.Transform3s(), coal.Sphere(1e-6), coal.Transform3s(np.eye(3), far), req, res)
            p = np.asarray(res.getNearestPoint1())
            assert mesh.nearest.signed_distance([p])[0] >= -1e-6, (name, p)


def test_a_robot_collides_with_the_other_robot_where_they_meet():
    robot = load("gripper3")
    me = robot.neutral()
    other = robot.neutral()
    for x, hits in ((3.0, False), (0.4, True)):
        other[robot.base_idx] = (x, 0.0, np.pi)
        scene = Scene(robot, link_obstacles(robot, other, "qarm2"))
        names = scene.collisions(me)
        assert bool(names) is hits, names
        assert all(b.startswith("obstacle:qarm2:") for _, b in names)
