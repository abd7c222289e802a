"""`imap view`: a recorded run as a rerun recording (.rrd), read back with rerun's own reader."""
from __future__ import annotations

import os
import subprocess
import sys
from collections import defaultdict

import numpy as np
import pytest
import trimesh
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message
from rerun.chunk import RrdReader

from genom import convert
from imap_cli import bagfile
from imap_cli.main import main
from imap_cli.view import grasps
from imap_robots import load

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BAG = os.path.join(ROOT, "bags", "pick_and_place.mcap")


def read_rrd(path) -> dict:
    """(entity path, static) -> the record batches of its chunks."""
    out = defaultdict(list)
    for chunk in RrdReader(str(path)).stream():
        out[chunk.entity_path, chunk.is_static].append(chunk.to_record_batch())
    return out


def timed(batches, component: str) -> tuple[np.ndarray, list]:
    """(bag_time ns, values) of a component over temporal chunks, in time order."""
    rows = sorted((t, v) for b in batches if component in b.schema.names
                  for t, v in zip(b.column("bag_time").cast("int64").to_pylist(), b.column(component).to_pylist())
                  if v is not None)
    return np.array([t for t, _ in rows]), [v for _, v in rows]


@pytest.fixture(scope="module")
def pick_and_place(tmp_path_factory):
    out = tmp_path_factory.mktemp("view") / "run.rrd"
    run = subprocess.run(["imap", "view", BAG, "--rrd", str(out)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    return read_rrd(out)


def test_the_robot_moves_on_the_bag_timeline_as_recorded(pick_and_place):
    states = [m for _, _, m in bagfile.read(BAG, ["/qarm/state"])]
    first, last = (np.array(s.position)[:2] for s in (states[0], states[-1]))
    for g in load("gripper3").geom.geometryObjects:
        assert pick_and_place["/world/robot/" + g.name, True], g.name             # its mesh, once
        t, _ = timed(pick_and_place["/world/robot/" + g.name, False], "Transform3D:translation")
        assert len(t) > 100 and np.all(np.diff(t) > 0), g.name                   # ~20 Hz of bag time
    t, base = timed(pick_and_place["/world/robot/base_link_0", False], "Transform3D:translation")
    base = np.array(base).reshape(-1, 3)
    assert np.allclose(base[0, :2], first, atol=1e-6) and np.allclose(base[-1, :2], last, atol=1e-6)
    assert np.linalg.norm(base[:, :2] - base[0, :2], axis=1).max() > 1.0        # it drove somewhere
    _, palm = timed(pick_and_place["/world/robot/gripper_palm_0", False], "Transform3D:mat3x3")
    assert np.ptp(np.array(palm).reshape(len(palm), -1), axis=0).max() > 0.5    # and turned its hand


def test_objects_furniture_and_the_held_can_follow_the_recorded_poses(pick_and_place):
    for name in ("soup_can", "mug", "kitchen_table", "living_table", "shelf"):
        _, mesh = timed(pick_and_place[f"/world/objects/{name}", False], "Mesh3D:vertex_positions")
        assert len(mesh) == 1 and len(mesh[0]) >= 8, name                         # logged once
    _, table = timed(pick_and_place["/world/objects/kitchen_table", False], "Transform3D:translation")
    _, can = timed(pick_and_place["/world/objects/soup_can", False], "Transform3D:translation")
    table, can = np.array(table).reshape(-1, 3), np.array(can).reshape(-1, 3)
    assert np.ptp(table, axis=0).max() == 0 and np.ptp(can[:, :2], axis=0).max() > 1.0
    assert np.linalg.norm(can[-1, :2] - table[-1, :2]) < 0.4 and can[-1, 2] > table[-1, 2]   # on it


def test_the_committed_regrasp_run_shows_the_box_put_down_once_then_standing_in_the_cubby(tmp_path):
    bag, out = os.path.join(ROOT, "bags", "regrasp.mcap"), tmp_path / "regrasp.rrd"
    run = subprocess.run(["imap", "view", bag, "--rrd", str(out)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    _, box = timed(read_rrd(out)["/world/objects/box", False], "Transform3D:translation")
    box = np.array(box).reshape(-1, 3)
    assert np.allclose(box[0], (1.0, 0.25, 0.7605), atol=1e-3)                     # lying, as in the scene
    assert np.allclose(box[-1], (0.92, -0.35, 0.82), atol=0.01)                    # standing in the cubby
    rested = [p for p, q in zip(box[1:], box[2:]) if np.allclose(p, q, atol=1e-6) and p[2] > 0.8
              and np.linalg.norm(p[:2] - (0.92, -0.35)) > 0.1]
    assert rested                                  # the intermediate placement: standing, away from the goal


def test_the_held_can_moves_with_the_hand_between_objmod_updates(pick_and_place):
    t_can, can = timed(pick_and_place["/world/objects/soup_can", False], "Transform3D:translation")
    t_palm, palm = timed(pick_and_place["/world/robot/gripper_palm_0", False], "Transform3D:translation")
    palm = dict(zip(t_palm, np.array(palm).reshape(-1, 3)))
    gaps = [np.linalg.norm(p - palm[t]) for t, p in zip(t_can, np.array(can).reshape(-1, 3)) if t in palm]
    objmod_updates = len([m for _, _, m in bagfile.read(BAG, ["/objmod/objects"])])
    assert len(gaps) > 2 * objmod_updates                                         # at the robot's pace
    assert np.ptp(gaps) < 1e-3, (min(gaps), max(gaps))                            # rigidly held


def test_grasp_candidates_contacts_cones_and_paths(pick_and_place):
    _, points = timed(pick_and_place["/world/grasps/plan_grasp_set/contacts", False], "Points3D:positions")
    _, colours = timed(pick_and_place["/world/grasps/plan_grasp_set/contacts", False], "Points3D:colors")
    assert len(points[-1]) == 30 and len(set(colours[-1])) > 1                  # 10 grasps x 3, by quality
    _, cones = timed(pick_and_place["/world/grasps/plan_grasp_set/cones", False], "Mesh3D:vertex_positions")
    assert len(cones[-1]) == 30 * (grasps.EDGES + 1)
    for part in ("frames", "contacts", "normals", "cones"):
        assert pick_and_place[f"/world/grasp/{part}", False], part               # the /gp/grasp poster
    for part in ("tool", "base"):
        t, strips = timed(pick_and_place[f"/world/path/{part}", False], "LineStrips3D:strips")
        assert len(t) == 3 and all(len(s[0]) >= 2 for s in strips), part        # three planned paths
    _, text = timed(pick_and_place["/imap/state", False], "TextLog:text")
    assert text[0] == ["pick_and_place: placements"] and "done" in text[-1][0]


def test_friction_cones_open_at_atan_mu_out_of_the_object():
    points, normals = np.zeros((2, 3)), np.array([[0, 0, 1.0], [1.0, 0, 0]])   # normals into the object
    vertices, triangles = grasps.cone_mesh(points, normals, 0.5)
    rim = vertices.reshape(2, grasps.EDGES + 1, 3)[:, 1:]
    cos = -(rim * normals[:, None]).sum(-1) / np.linalg.norm(rim, axis=-1)
    assert np.allclose(cos, np.cos(np.arctan(0.5))) and triangles.max() == len(vertices) - 1


def write_bag(path, messages):
    """A small rosbag2 MCAP: (topic, type name, message, log time ns)."""
    bag = bagfile.BagWriter(str(path))
    for topic, type_name, msg, t in messages:
        bag.add_topic(topic, type_name, bagfile.qos_yaml([QoSProfile(depth=1)]))
        bag.write(topic, serialize_message(msg), int(t))
    bag.close()


def test_a_bag_without_robot_states_still_converts(tmp_path):
    from geometry_msgs.msg import Point, Vector3
    from imap_interfaces.msg import Grasp, ImapState, ObjectModel, Objects
    from imap_interfaces.srv import PlanGrasp
    from genom import convert
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    cube = ObjectModel(id="cube", source="box:0.1,0.1,0.1", mesh=convert.mesh_msg(
        [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]], [[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]]))
    path = JointTrajectory(joint_names=["base_x", "base_y"], points=[
        JointTrajectoryPoint(positions=[0.0, 0.0]), JointTrajectoryPoint(positions=[1.0, 0.5])])
    request, reply = PlanGrasp.Event(), PlanGrasp.Event()
    request.info.event_type, request.request = 1, [PlanGrasp.Request(object_id="cube", friction=0.8)]
    grasp = Grasp(contacts=[Point(x=0.1), Point(x=-0.1)], normals=[Vector3(x=-1.0), Vector3(x=1.0)], quality=0.1)
    reply.info.event_type, reply.response = 2, [PlanGrasp.Response(success=True, grasp=grasp)]
    event = "imap_interfaces/srv/PlanGrasp_Event"
    write_bag(tmp_path / "small.mcap", [
        ("/objmod/objects", "imap_interfaces/msg/Objects", Objects(objects=[cube]), 10**9),
        ("/gp/plan_grasp/_service_event", event, request, 1.2 * 10**9),
        ("/gp/plan_grasp/_service_event", event, reply, 1.5 * 10**9),
        ("/gp/path", "trajectory_msgs/msg/JointTrajectory", path, 2 * 10**9),
        ("/imap/state", "imap_interfaces/msg/ImapState", ImapState(task="pick_and_place", state="grasps"), 3 * 10**9),
        ("/objmod/objects", "imap_interfaces/msg/Objects", Objects(), 4 * 10**9)])
    assert main(["view", str(tmp_path / "small.mcap")]) == 0                    # default: small.rrd
    rrd = read_rrd(tmp_path / "small.rrd")
    assert not any(e.startswith("/world/robot") for e, _ in rrd)
    _, base = timed(rrd["/world/path/base", False], "LineStrips3D:strips")
    assert np.allclose(np.array(base[0][0])[:, :2], [[0, 0], [1.0, 0.5]])
    t, _ = timed(rrd["/world/objects/cube", False], "Transform3D:translation")
    assert list(t) == [10**9]
    cleared, _ = timed(rrd["/world/objects/cube", False], "Clear:is_recursive")
    assert list(cleared) == [4 * 10**9]                                          # it left the world model
    _, text = timed(rrd["/imap/state", False], "TextLog:text")
    assert text == [["pick_and_place: grasps"]]
    _, cones = timed(rrd["/world/grasps/plan_grasp/cones", False], "Mesh3D:vertex_positions")
    cone = np.array(cones[0])[:grasps.EDGES + 1]                               # at (0.1, 0, 0), out along +x
    axis = (cone[1:] - cone[0]) / np.linalg.norm(cone[1:] - cone[0], axis=1, keepdims=True)
    assert np.allclose(axis[:, 0], np.cos(np.arctan(0.8)))                     # the request's friction


def test_decomposition_parts_sit_on_their_object_and_double_grasps_show(tmp_path):
    from geometry_msgs.msg import Point, Vector3
    from imap_interfaces.msg import Grasp, ObjectModel, Objects
    from imap_interfaces.srv import Decompose, PlanDoubleGrasp
    from genom import convert

    box = trimesh.creation.box((0.04, 0.04, 0.3))
    pose = np.eye(4)
    pose[:3, 3] = (1.0, 2.0, 0.9)
    bar = ObjectModel(id="bar", mesh=convert.mesh_msg(box.vertices, box.faces), pose=convert.pose_msg(pose))
    halves = [trimesh.creation.box((0.04, 0.04, 0.15), transform=trimesh.transformations.translation_matrix((0, 0, z)))
              for z in (0.075, -0.075)]
    ask, parts = Decompose.Event(), Decompose.Event()
    ask.info.event_type, ask.request = 1, [Decompose.Request(object_id="bar")]
    parts.info.event_type, parts.response = 2, [Decompose.Response(
        success=True, parts=[convert.mesh_msg(h.vertices, h.faces) for h in halves])]
    grasp = Grasp(contacts=[Point(x=0.02), Point(x=-0.02), Point(x=-0.02)], normals=[Vector3(x=-1.0)] * 3, quality=0.1)
    double = PlanDoubleGrasp.Event()
    double.info.event_type, double.response = 2, [PlanDoubleGrasp.Response(success=True, first=grasp, second=grasp)]
    write_bag(tmp_path / "parts.mcap", [
        ("/objmod/objects", "imap_interfaces/msg/Objects", Objects(objects=[bar]), 10**9),
        ("/gp/decompose/_service_event", "imap_interfaces/srv/Decompose_Event", ask, 2 * 10**9),
        ("/gp/decompose/_service_event", "imap_interfaces/srv/Decompose_Event", parts, 3 * 10**9),
        ("/gp/plan_double_grasp/_service_event", "imap_interfaces/srv/PlanDoubleGrasp_Event", double, 4 * 10**9)])
    assert main(["view", str(tmp_path / "parts.mcap")]) == 0
    rrd = read_rrd(tmp_path / "parts.rrd")
    _, at = timed(rrd["/world/decomposition", False], "Transform3D:translation")
    assert np.allclose(at[-1], (1.0, 2.0, 0.9))                                # on the bar
    for k, half in enumerate(halves):
        _, v = timed(rrd[f"/world/decomposition/{k}", False], "Mesh3D:vertex_positions")
        assert np.allclose(np.array(v[0]).reshape(-1, 3), half.vertices)
    _, points = timed(rrd["/world/grasps/plan_double_grasp/contacts", False], "Points3D:positions")
    assert len(points[-1]) == 6                                                 # two grasps, three contacts


def test_a_missing_or_unreadable_bag_is_refused_with_exit_code_2(tmp_path, capsys):
    assert main(["view", str(tmp_path / "nothing.mcap")]) == 2
    assert "No such file" in capsys.readouterr().err
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file" * 100)
    assert main(["view", str(tmp_path / "junk.mcap")]) == 2
    assert "not a readable MCAP file" in capsys.readouterr().err
    assert not (tmp_path / "junk.rrd").exists()


def test_the_viewer_loads_no_planner():
    """imap view reads messages: neither gP's node nor OMPL, pinocchio's planners, coal loops."""
    code = ("import sys, imap_cli.view; "
            "assert 'ompl' not in sys.modules and 'gp_node.node' not in sys.modules, "
            "sorted(m for m in sys.modules if m.startswith(('ompl', 'gp_node')))")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_light_poses_poster_moves_the_mesh_of_the_meshes_poster(tmp_path):
    """A bag of ObjMod's small posters (issue 14): the mesh from /objmod/meshes by (id, revision),
    logged once, moved at every /objmod/poses message; /objmod/objects (whole) adds nothing then."""
    from imap_interfaces.msg import Objects
    from objmod_node import model
    from objmod_node.msgs import FLAT, LIGHT, WHOLE, MessageCache

    box = trimesh.creation.box((0.1, 0.1, 0.1))
    cube, cache = model.build("cube", "box:0.1,0.1,0.1", box.vertices, box.faces), MessageCache()
    pose = np.eye(4)
    pose[0, 3] = 0.5
    moved = cube.moved(pose)

    def poster(m, form):
        return Objects(objects=[cache.model_msg(m, form=form)])
    typ = "imap_interfaces/msg/Objects"
    write_bag(tmp_path / "light.mcap", [
        ("/objmod/poses", typ, poster(cube, LIGHT), 10**9), ("/objmod/meshes", typ, poster(cube, FLAT), 1.1 * 10**9),
        ("/objmod/objects", typ, poster(cube, WHOLE), 1.2 * 10**9), ("/objmod/poses", typ, poster(moved, LIGHT), 2 * 10**9)])
    assert main(["view", str(tmp_path / "light.mcap")]) == 0
    rrd = read_rrd(tmp_path / "light.rrd")
    t, at = timed(rrd["/world/objects/cube", False], "Transform3D:translation")
    assert list(t) == [10**9, 2 * 10**9] and np.allclose(np.array(at[-1]).ravel(), (0.5, 0, 0))
    t_mesh, v = timed(rrd["/world/objects/cube", False], "Mesh3D:vertex_positions")
    assert list(t_mesh) == [int(1.1 * 10**9)] and np.allclose(np.array(v[0]).reshape(-1, 3), cube.vertices)


def test_the_human_stands_where_its_pose_says_and_its_hand_moves_with_its_poster(tmp_path):
    from geometry_msgs.msg import PoseStamped

    from imap_robots.human import Human

    stand, rest, reach = PoseStamped(), PoseStamped(), PoseStamped()
    stand.pose.position.x, stand.pose.position.y, stand.pose.orientation.w = 2.3, 1.0, 1.0
    rest.pose.position.z = reach.pose.position.z = 1.0
    rest.pose.orientation.w = reach.pose.orientation.w = 1.0
    reach.pose.position.x = 1.8
    typ = "geometry_msgs/msg/PoseStamped"
    write_bag(tmp_path / "human.mcap", [("/human/pose", typ, stand, 10**9), ("/human/hand", typ, rest, 1.5 * 10**9),
                                        ("/human/hand", typ, reach, 2 * 10**9)])
    assert main(["view", str(tmp_path / "human.mcap")]) == 0
    rrd = read_rrd(tmp_path / "human.rrd")
    _, torso = timed(rrd["/world/human/torso", False], "Transform3D:translation")
    assert np.allclose(torso[0], Human((2.3, 1.0, 0.0)).body()[2][2][:3, 3])
    t, palm = timed(rrd["/world/human/hand/0", False], "Transform3D:translation")   # the palm behind the frame
    assert list(t) == [1.5 * 10**9, 2 * 10**9] and np.allclose(np.array(palm).reshape(-1, 3)[:, 0], [0.0, 1.8])
