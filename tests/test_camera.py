"""The wrist depth camera (camera_node, thesis 5.2.3): depth by ray casting checked against analytic
shapes, the noise model's statistics and seeds, the image messages; then the module across
processes: a capture of the kitchen's unseen can from the robot's state, checked by an independent
ray cast (trimesh's own triangle intersector, not Embree), posters a late subscriber receives, and
a refused request."""
import os

import numpy as np
import pytest
import trimesh

from camera_node.depth import Intrinsics, points, render, world_mesh
from camera_node.noise import NoiseModel
from camera_node.node import depth_of, image_msg, info_msg, intrinsics_of
from imap_core.raycast import Caster

K = Intrinsics.from_fov(160, 120, 60)


def _looking_down(height: float) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])    # optical z down, x along world x
    pose[:3, 3] = (0.0, 0.0, height)
    return pose


def _caster(*meshes) -> Caster:
    return Caster(world_mesh([(m.vertices, m.faces, np.eye(4)) for m in meshes]))


def test_a_plane_seen_square_on_has_one_depth_and_a_slanted_one_the_analytic_depth():
    table = trimesh.creation.box((4.0, 4.0, 0.1))                 # top at z = 0.05
    view = render(_caster(table), _looking_down(0.65), K)
    np.testing.assert_allclose(view.depth, 0.6, atol=1e-6)          # z-depth, not the ray length
    np.testing.assert_allclose(view.cos_incidence[K.height // 2, K.width // 2], 1.0, atol=1e-4)   # half a pixel off axis
    tilt = np.radians(30)                                          # the plane z = -x tan(30 deg)
    slope = trimesh.creation.box((4.0, 4.0, 0.01), transform=trimesh.transformations.rotation_matrix(tilt, (0, 1, 0)))
    slope.apply_translation(-np.array([0, 0, 0.005 / np.cos(tilt)]))   # its top face through the origin
    view = render(_caster(slope), _looking_down(1.0), K)
    d = K.rays()                                                    # optical frame, z = 1
    x_world = d[:, 0] * view.depth.ravel()                          # optical x = world x
    np.testing.assert_allclose(1.0 - view.depth.ravel(), -x_world * np.tan(tilt), atol=1e-5)
    normal_in_optical = [np.sin(tilt), 0.0, -np.cos(tilt)]      # the slope's normal (world (sin, 0, cos))
    cos = np.abs((d / np.linalg.norm(d, axis=1)[:, None]) @ normal_in_optical)
    np.testing.assert_allclose(view.cos_incidence.ravel(), cos, atol=1e-5)


def test_the_points_of_a_sphere_lie_on_it_and_nothing_is_nan_inside_its_disc():
    sphere = trimesh.creation.icosphere(subdivisions=5, radius=0.05)
    view = render(_caster(sphere), _looking_down(0.5), K)
    p = points(view.depth, K, _looking_down(0.5))
    assert len(p) > 500
    np.testing.assert_allclose(np.linalg.norm(p, axis=1), 0.05, atol=2e-4)   # the icosphere's facets
    assert np.isnan(view.depth[0, 0]) and view.faces[0, 0] == -1              # the corner sees nothing
    assert np.all(view.depth[np.isfinite(view.depth)] >= 0.45 - 1e-6)


def test_noise_is_depth_proportional_seeded_quantised_and_drops_grazing_returns():
    model = NoiseModel()
    depth = np.full((200, 200), 0.5)
    cos = np.ones_like(depth)
    a, b, again = model.apply(depth, cos, 1), model.apply(depth, cos, 2), model.apply(depth, cos, 1)
    np.testing.assert_array_equal(np.isnan(a), np.isnan(again))
    np.testing.assert_array_equal(a[np.isfinite(a)], again[np.isfinite(again)])   # the same seed, the same image
    assert not np.array_equal(np.nan_to_num(a), np.nan_to_num(b))
    err = a[np.isfinite(a)] - 0.5
    assert 0.0017 < err.std() < 0.0023                     # 2 mm at 0.5 m (plus 1 mm steps)
    np.testing.assert_allclose(a[np.isfinite(a)] / model.quantum, np.round(a[np.isfinite(a)] / model.quantum), atol=1e-6)
    assert 0.005 < np.isnan(a).mean() < 0.02                # the 1 % dropout
    far = model.apply(np.full((200, 200), 2.0), cos, 3)
    assert 0.0075 < np.nanstd(far - 2.0) < 0.0085         # 8 mm at 2 m
    grazing = model.apply(depth, np.full_like(depth, np.cos(np.radians(85))), 4)
    assert np.isnan(grazing).all()
    slanted = model.apply(depth, np.full_like(depth, 0.5), 5)  # 60 deg: twice the noise
    assert 0.0037 < np.nanstd(slanted - 0.5) < 0.0043
    assert np.isnan(model.apply(np.full((4, 4), np.nan), np.full((4, 4), np.nan), 6)).all()


def test_image_and_camera_info_messages_round_trip():
    depth = np.array([[0.5, np.nan, 1.25], [2.0, 0.1, np.nan]])
    back = depth_of(image_msg(depth, None))
    np.testing.assert_array_equal(np.isnan(back), np.isnan(depth))
    np.testing.assert_allclose(back[np.isfinite(back)], depth[np.isfinite(depth)], rtol=1e-7)
    info = info_msg(K, None)
    assert intrinsics_of(info) == K and info.width == 160 and info.height == 120
    with pytest.raises(ValueError, match="32FC1"):
        msg = image_msg(depth, None)
        msg.encoding = "16UC1"
        depth_of(msg)


# ---- across processes ---------------------------------------------------------------------------
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CAMERA_GRAPH = """modules:
  qarm: {package: qarm_sim_node, executable: qarm_sim_node, component: "qarm_sim_node.node:component",
         parameters: {scene: %(scene)s}}
  objmod: {package: objmod_node, executable: objmod_node, component: "objmod_node.node:component",
           parameters: {scene: %(scene)s}}
  camera: {package: camera_node, executable: camera_node, component: "camera_node.node:component"}
"""


@pytest.fixture(scope="module")
def camera_graph(tmp_path_factory, client):
    """The graph, and the session's client node (closing a node of our own would shut rclpy down
    under the session's)."""
    from helpers import Graph
    path = tmp_path_factory.mktemp("camera") / "graph.yaml"
    path.write_text(CAMERA_GRAPH % {"scene": os.path.join(ROOT, "scenes", "unknown_can.yaml")})
    with Graph(str(path), "--timeout", "240", timeout=240):
        yield client


def _arm_looking_at_the_can(client):
    """Moves the arm so that the camera looks down at the living table's unseen can."""
    from imap_interfaces.srv import Goto
    from sensor_msgs.msg import JointState
    from imap_robots import load
    from gp_node import reach as R
    from imap_robots.scene import Scene
    from objmod_node import scene_file, view_reach, views

    scene = scene_file.load(os.path.join(ROOT, "scenes", "unknown_can.yaml"))
    can = scene.unseen[0]
    v = can.vertices @ can.pose[:3, :3].T + can.pose[:3, 3]
    centre = (v.min(0) + v.max(0)) / 2
    robot = load("gripper3")
    world = Scene(robot, scene_file.to_obstacles(scene) + [(p.id, p.vertices, p.faces, p.pose) for p in scene.movable])
    found = view_reach.view_configuration(robot, world, views.look_at(centre + [0.0, 0.0, 0.45], centre), robot.neutral(),
                                          centre, np.random.default_rng(0))
    assert found is not None
    q = found[0]
    names = list(R.P.BASE_JOINTS) + list(R.P.ARM_JOINTS)
    rep = client.call(Goto, "/qarm/goto", timeout=120, target=JointState(name=names, position=[float(q[robot.index[n]]) for n in names]))
    assert rep.success, rep.detail
    return robot, q, can


def test_a_capture_sees_the_unseen_can_where_an_independent_ray_cast_does(camera_graph):
    from imap_interfaces.srv import Capture
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import CameraInfo, Image
    from genom import convert

    client = camera_graph
    robot, q, can = _arm_looking_at_the_can(client)
    rep = client.call(Capture, "/camera/capture", timeout=60, noiseless=True)
    assert rep.success, rep.detail
    assert (rep.depth.width, rep.depth.height, rep.depth.encoding) == (320, 240, "32FC1")
    pose = convert.pose_matrix(rep.camera_pose)
    np.testing.assert_allclose(pose, robot.frame_pose(q, "camera"), atol=1e-6)   # the state's camera frame
    depth, k = depth_of(rep.depth), intrinsics_of(rep.info)
    # an independent ray cast (trimesh's own triangle intersector, not Embree) of the TRUE can alone:
    # where its rays meet the can, the camera's depth is the can's (or nearer: the mug may hide it)
    v = can.vertices @ can.pose[:3, :3].T + can.pose[:3, 3]
    truth = trimesh.ray.ray_triangle.RayMeshIntersector(trimesh.Trimesh(v, can.faces))
    d = k.rays()[::5]
    dirs = (d / np.linalg.norm(d, axis=1)[:, None]) @ pose[:3, :3].T
    loc, ray, _ = truth.intersects_location(np.repeat(pose[None, :3, 3], len(d), 0), dirs, multiple_hits=False)
    expected = np.linalg.norm(loc - pose[:3, 3], axis=1) / np.linalg.norm(d[ray], axis=1)
    got = depth.ravel()[::5][ray]
    assert len(ray) > 200 and np.all(got <= expected + 1e-4)
    assert np.mean(np.abs(got - expected) <= 1e-4) > 0.95
    # the can is in the picture: returns within its box
    pts = points(depth, k, pose)
    inside = np.all((pts >= v.min(0) - 1e-3) & (pts <= v.max(0) + 1e-3), axis=1)
    assert inside.sum() > 1000                                   # ~40 x 40 pixels at 0.45 m
    # a noisy capture differs, and a late subscriber gets the posters
    noisy = client.call(Capture, "/camera/capture", timeout=60, seed=7)
    assert noisy.success and 0 < noisy.returns < rep.returns
    latched = client.latest(Image, "/camera/depth", timeout=30)
    np.testing.assert_array_equal(np.isnan(depth_of(latched)), np.isnan(depth_of(noisy.depth)))
    assert client.latest(CameraInfo, "/camera/info", timeout=30).k[0] == pytest.approx(k.fx)
    np.testing.assert_allclose(convert.pose_matrix(client.latest(PoseStamped, "/camera/pose", timeout=30).pose), pose, atol=1e-9)


def test_a_bad_capture_request_is_refused_and_the_module_keeps_serving(camera_graph):
    from imap_interfaces.srv import Capture
    client = camera_graph
    bad = client.call(Capture, "/camera/capture", timeout=60, seed=2**32 - 1)
    assert not bad.success and bad.exception == "genom::bad_input" and "seed" in bad.detail
    assert client.call(Capture, "/camera/capture", timeout=60, seed=3).success
