"""`imap view` of the wrist camera (view/camera.py): a recorded run of qarm + objmod (the unknown can's
scene) + camera, three captures from two arm poses, shown as a Pinhole at each capture's pose with its
depth image, the fused cloud and the ghosted unseen can, read back with rerun's own reader; the same
bag's camera topics decoded by a second reader (mcap + mcap-ros2-support). Then, from a bag built of
messages, a model from views labelled reconstructed once the can is no longer unseen."""
from __future__ import annotations

import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

from camera_node.depth import points
from camera_node.node import depth_of, intrinsics_of
from genom import convert
from imap_cli import bagfile
from imap_cli.view import camera
from test_view import read_rrd, timed, write_bag

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "scenes", "unknown_can.yaml")
GRAPH = """modules:
  qarm: {package: qarm_sim_node, executable: qarm_sim_node, component: "qarm_sim_node.node:component",
         parameters: {scene: %(scene)s, time_scale: 4.0}}
  objmod: {package: objmod_node, executable: objmod_node, component: "objmod_node.node:component",
           parameters: {scene: %(scene)s}}
  camera: {package: camera_node, executable: camera_node, component: "camera_node.node:component"}
"""
TOPICS = ("/camera/depth", "/camera/info", "/camera/pose", "/objmod/unseen", "/objmod/poses", "/objmod/meshes",
          "/qarm/state")
EYES = ((0.0, 0.0, 0.45), (-0.3, 0.15, 0.3))   # camera positions from the can's centre (world)


class Recorder:
    """`imap record FILE --topics ...` as a process, stopped by SIGINT (as Ctrl-C)."""

    def __init__(self, path: str):
        self.proc = subprocess.Popen(["imap", "record", path, "--topics", *TOPICS], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, start_new_session=True)
        self.lines: list[str] = []
        threading.Thread(target=lambda: self.lines.extend(self.proc.stdout), daemon=True).start()

    def wait_for(self, topics, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while not all(any(f"+ {t} " in line for line in list(self.lines)) for t in topics):
            assert time.monotonic() < deadline, "the recorder did not subscribe:\n" + "".join(self.lines)
            time.sleep(0.05)

    def stop(self) -> int:
        try:
            self.proc.send_signal(signal.SIGINT)
            return self.proc.wait(timeout=20)
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()


def _look_at_the_can(client, eye) -> None:
    """The arm moved so that the camera, at the can's centre + `eye`, looks at it (as test_camera)."""
    from gp_node import reach as R
    from imap_interfaces.srv import Goto
    from imap_robots import load
    from imap_robots.scene import Scene
    from objmod_node import scene_file, view_reach, views
    from sensor_msgs.msg import JointState

    scene = scene_file.load(SCENE)
    can = scene.unseen[0]
    v = can.vertices @ can.pose[:3, :3].T + can.pose[:3, 3]
    centre = (v.min(0) + v.max(0)) / 2
    robot = load("gripper3")
    world = Scene(robot, scene_file.to_obstacles(scene) + [(p.id, p.vertices, p.faces, p.pose) for p in scene.movable])
    found = view_reach.view_configuration(robot, world, views.look_at(centre + eye, centre), robot.neutral(),
                                          centre, np.random.default_rng(0))
    assert found is not None, eye
    names = list(R.P.BASE_JOINTS) + list(R.P.ARM_JOINTS)
    target = JointState(name=names, position=[float(found[0][robot.index[n]]) for n in names])
    rep = client.call(Goto, "/qarm/goto", timeout=120, target=target)
    assert rep.success, rep.detail


@pytest.fixture(scope="module")
def run(tmp_path_factory, client):
    """The recorded bag, the capture replies, the .rrd read back, the view's seconds (the session's
    client node: closing one of our own would shut rclpy down under it)."""
    from helpers import Graph
    from imap_interfaces.srv import Capture

    tmp = tmp_path_factory.mktemp("view_camera")
    (tmp / "graph.yaml").write_text(GRAPH % {"scene": SCENE})
    bag, rrd = str(tmp / "camera.mcap"), str(tmp / "camera.rrd")
    with Graph(str(tmp / "graph.yaml"), "--timeout", "240", timeout=240):
        recorder = Recorder(bag)
        try:
            recorder.wait_for(TOPICS)
            replies = []
            for eye, fields in ((EYES[0], {"noiseless": True}), (None, {"seed": 7}), (EYES[1], {"seed": 8})):
                if eye is not None:
                    _look_at_the_can(client, eye)
                rep = client.call(Capture, "/camera/capture", timeout=60, **fields)
                assert rep.success, rep.detail
                replies.append(rep)
        finally:
            stopped = recorder.stop()
    assert stopped == 0, "".join(recorder.lines)
    start = time.monotonic()
    view = subprocess.run(["imap", "view", bag, "--rrd", rrd], capture_output=True, text=True, timeout=120)
    assert view.returncode == 0, view.stdout + view.stderr
    return bag, replies, read_rrd(rrd), time.monotonic() - start


def _captures(bag):
    """(log time of /camera/depth, depth, its message) per capture, and the last info, from the bag."""
    depths = [(t, depth_of(m), m) for _, t, m in bagfile.read(bag, ["/camera/depth"])]
    info = [m for _, _, m in bagfile.read(bag, ["/camera/info"])][-1]
    poses = [m for _, _, m in bagfile.read(bag, ["/camera/pose"])]
    return depths, info, poses


def test_each_capture_is_a_pinhole_at_its_pose_with_its_depth_image_at_its_time(run):
    bag, replies, rrd, seconds = run
    assert seconds < 60
    depths, info, poses = _captures(bag)
    assert len(depths) == len(poses) == 3                                          # every capture recorded
    for (_, d, m), rep in zip(depths, replies):
        np.testing.assert_array_equal(np.isnan(d), np.isnan(depth_of(rep.depth)))
        assert m.header.stamp == rep.depth.header.stamp
    times = np.array([t for t, _, _ in depths])
    sensor = rrd["/world/camera/sensor", False]
    t, K = timed(sensor, "Pinhole:image_from_camera")
    np.testing.assert_array_equal(t, times)                                        # at each capture's log time
    k = intrinsics_of(info)
    np.testing.assert_allclose(np.array(K[0]).reshape(3, 3).T, k.K)                # column-major
    assert timed(sensor, "Pinhole:resolution")[1][0] == [[320.0, 240.0]]
    t, at = timed(sensor, "Transform3D:translation")
    np.testing.assert_array_equal(t, times)
    np.testing.assert_allclose(np.array(at).reshape(-1, 3), [convert.pose_matrix(p.pose)[:3, 3] for p in poses], atol=1e-6)
    assert np.linalg.norm(np.ptp(np.array(at).reshape(-1, 3), axis=0)) > 0.1      # two arm poses
    t, buffers = timed(rrd["/world/camera/sensor/depth", False], "DepthImage:buffer")
    np.testing.assert_array_equal(t, times)
    _, formats = timed(rrd["/world/camera/sensor/depth", False], "DepthImage:format")
    assert timed(rrd["/world/camera/sensor/depth", False], "DepthImage:meter")[1][0] == [1.0]
    for (_, d, _), buffer, fmt in zip(depths, buffers, formats):
        assert (fmt[0]["height"], fmt[0]["width"]) == d.shape == (240, 320)
        shown = np.frombuffer(bytes(buffer[0]), dtype="<f4").reshape(d.shape)
        seen = np.isfinite(d)
        assert 0.2 < seen.mean() < 1.0
        row, col = np.argwhere(seen)[len(np.argwhere(seen)) // 2]
        assert shown[row, col] == np.float32(d[row, col]) > 0.1                    # a pixel as recorded, metres
        np.testing.assert_array_equal(shown[seen], d[seen].astype(np.float32))
        assert np.all(shown[~seen] == 0)                                            # no return: rerun's "no data"


def test_the_fused_cloud_holds_every_capture_so_far_in_the_world(run):
    from objmod_node import scene_file

    bag, _, rrd, _ = run
    depths, info, poses = _captures(bag)
    k = intrinsics_of(info)
    can = scene_file.load(SCENE).unseen[0]
    v = can.vertices @ can.pose[:3, :3].T + can.pose[:3, 3]
    lower, upper = v.min(0) - 0.005, v.max(0) + 0.005
    for n, ((t0, d, _), pose) in enumerate(zip(depths, poses), 1):
        t, cloud = timed(rrd[f"/world/camera/cloud/{n}", False], "Points3D:positions")
        assert list(t) == [t0]                                                      # logged once, at its capture
        p = np.array(cloud[0]).reshape(-1, 3)
        full = points(d, k, convert.pose_matrix(pose.pose))
        assert 0.5 * camera.POINTS < len(p) <= camera.POINTS < len(full)             # subsampled
        np.testing.assert_allclose(p, full[::-(-len(full) // camera.POINTS)], atol=1e-5)   # world frame
        on_can = np.all((p >= lower) & (p <= upper), axis=1).sum()
        assert on_can > 50, on_can                                                  # the can is in every view
    t, origins = timed(rrd["/world/camera/views", False], "Arrows3D:origins")
    assert [len(o) for o in origins] == [1, 2, 3] and list(t) == [t for t, _, _ in depths]
    _, colours = timed(rrd["/world/camera/cloud/3", False], "Points3D:colors")
    assert colours[0] != timed(rrd["/world/camera/cloud/1", False], "Points3D:colors")[1][0]   # one colour a view


def test_the_unseen_can_is_ghosted_where_the_scene_puts_it(run):
    from objmod_node import scene_file

    _, _, rrd, _ = run
    can = scene_file.load(SCENE).unseen[0]
    _, mesh = timed(rrd["/world/unseen/soup_can", False], "Mesh3D:vertex_positions")
    _, albedo = timed(rrd["/world/unseen/soup_can", False], "Mesh3D:albedo_factor")
    assert len(mesh) == 1 and len(mesh[0]) == len(can.vertices)                     # logged once
    assert albedo[0][0] & 0xFF < 255                                                # translucent (RGBA, A low)
    _, at = timed(rrd["/world/unseen/soup_can", False], "Transform3D:translation")
    np.testing.assert_allclose(at[-1][0], can.pose[:3, 3], atol=1e-6)
    assert not any(e.startswith("/world/objects/soup_can") for e, _ in rrd)         # not a model


def test_a_second_reader_decodes_the_camera_topics(run):
    """mcap's reader with mcap-ros2-support's decoder (the schema text the recorder wrote, not rclpy)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    bag, replies, _, _ = run
    got = {"/camera/depth": [], "/camera/info": []}
    with open(bag, "rb") as f:
        for schema, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=list(got)):
            got[channel.topic].append((schema.name, msg))
    assert {name for name, _ in got["/camera/depth"]} == {"sensor_msgs/msg/Image"}
    assert len(got["/camera/depth"]) == len(replies)
    for (_, img), rep in zip(got["/camera/depth"], replies):
        assert (img.height, img.width, img.encoding, img.step) == (240, 320, "32FC1", 320 * 4)
        d = np.frombuffer(bytes(img.data), dtype="<f4").reshape(240, 320)
        np.testing.assert_array_equal(np.nan_to_num(d, nan=-1), np.nan_to_num(depth_of(rep.depth), nan=-1))
    name, info = got["/camera/info"][-1]
    assert name == "sensor_msgs/msg/CameraInfo" and (info.width, info.height) == (320, 240)
    np.testing.assert_allclose(info.k, list(replies[-1].info.k))
    assert info.distortion_model == "plumb_bob" and len(info.p) == 12


def test_a_model_from_views_is_labelled_reconstructed_and_the_can_is_no_longer_ghosted(tmp_path):
    """A bag of messages (serialised as the recorder writes them): the can unseen, then modelled from
    views (ObjMod's posters after model_from_views), then replaced by a library model; and a capture
    whose pose came before its depth image, its info an earlier one."""
    import trimesh
    from geometry_msgs.msg import PoseStamped
    from imap_interfaces.msg import ObjectModel, Objects
    from camera_node.depth import Intrinsics
    from camera_node.node import image_msg, info_msg
    from builtin_interfaces.msg import Time

    box = trimesh.creation.box((0.06, 0.06, 0.1))
    pose = np.eye(4)
    pose[:3, 3] = (1.15, -0.2, 0.72)

    def objects(source, unseen=False):
        o = ObjectModel(id="soup_can", source=source, pose=convert.pose_msg(pose), revision=0 if unseen else 1)
        o.center_of_mass.z = 0.05
        o.vertices, o.triangles = convert.flat_mesh(box.vertices, box.faces)
        return Objects(objects=[o])

    k = Intrinsics.from_fov(16, 12, 60)
    depth = np.full((12, 16), 0.5)
    depth[0, 0] = np.nan
    stamp = Time(sec=5, nanosec=7)
    eye = PoseStamped(pose=convert.pose_msg(np.eye(4)))
    eye.header.stamp = stamp
    light = objects("views:3")
    light.objects[0].vertices, light.objects[0].triangles = [], []
    s = 10**9
    write_bag(tmp_path / "views.mcap", [
        ("/camera/info", "sensor_msgs/msg/CameraInfo", info_msg(k, Time(sec=1)), 1 * s),
        ("/objmod/unseen", "imap_interfaces/msg/Objects", objects("ycb:005_tomato_soup_can", unseen=True), 1 * s),
        ("/camera/pose", "geometry_msgs/msg/PoseStamped", eye, 2 * s + 1),
        ("/camera/depth", "sensor_msgs/msg/Image", image_msg(depth, stamp), 2 * s + 2),
        ("/objmod/meshes", "imap_interfaces/msg/Objects", objects("views:3"), 3 * s),
        ("/objmod/poses", "imap_interfaces/msg/Objects", light, 3 * s),
        ("/objmod/unseen", "imap_interfaces/msg/Objects", Objects(), 3 * s),
        ("/objmod/poses", "imap_interfaces/msg/Objects", Objects(objects=[ObjectModel(
            id="soup_can", source="ycb:005_tomato_soup_can", pose=convert.pose_msg(pose), revision=2)]), 4 * s),
    ])
    assert subprocess.run(["imap", "view", str(tmp_path / "views.mcap")], capture_output=True, timeout=120).returncode == 0
    rrd = read_rrd(tmp_path / "views.rrd")
    t, _ = timed(rrd["/world/camera/sensor", False], "Pinhole:image_from_camera")
    assert list(t) == [2 * s + 2]                                                   # at its depth image's time
    _, buffer = timed(rrd["/world/camera/sensor/depth", False], "DepthImage:buffer")
    shown = np.frombuffer(bytes(buffer[0][0]), dtype="<f4").reshape(12, 16)
    assert shown[0, 0] == 0 and shown[5, 5] == np.float32(0.5)
    _, cloud = timed(rrd["/world/camera/cloud/1", False], "Points3D:positions")
    assert len(cloud[0]) == depth.size - 1
    _, mesh = timed(rrd["/world/objects/soup_can", False], "Mesh3D:vertex_positions")
    assert len(mesh) == 1 and len(mesh[0]) == len(box.vertices)                    # drawn as any model
    t, label = timed(rrd["/world/objects/soup_can/reconstructed", False], "Points3D:labels")
    assert list(t) == [3 * s] and label == [["soup_can: reconstructed (views:3)"]]
    np.testing.assert_allclose(timed(rrd["/world/objects/soup_can/reconstructed", False], "Points3D:positions")[1][0],
                               [[0, 0, 0.05]])
    cleared, _ = timed(rrd["/world/objects/soup_can/reconstructed", False], "Clear:is_recursive")
    assert list(cleared) == [4 * s]                                                 # another source: no label
    cleared, _ = timed(rrd["/world/unseen/soup_can", False], "Clear:is_recursive")
    assert list(cleared) == [3 * s]                                                 # modelled: no longer unseen
