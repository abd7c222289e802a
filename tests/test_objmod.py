"""ObjMod: scene files (plain loader), the world model, and the module across processes."""
import math
import os
import time
import textwrap

import numpy as np
import pytest
import trimesh

from objmod_node import resting, scene_file
from objmod_node.errors import ObjmodError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KITCHEN = os.path.join(ROOT, "scenes", "kitchen.yaml")


def world_vertices(part):
    return part.vertices @ part.pose[:3, :3].T + part.pose[:3, 3]


def write_scene(tmp_path, text, name="scene.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return str(path)


# scene files ------------------------------------------------------------------------------------
def test_kitchen_scene_puts_the_ycb_mug_on_the_living_room_table():
    scene = scene_file.load(KITCHEN)
    table, mug = scene.part("living_table"), scene.part("mug")
    assert table.fixed and table.support and not mug.fixed
    assert world_vertices(table)[:, 2].max() == pytest.approx(0.72)
    assert mug.source == "ycb:025_mug" and len(mug.faces) == 16384        # the real YCB mesh
    assert world_vertices(mug)[:, 2].min() == pytest.approx(0.72, abs=1e-6)  # resting on the top
    np.testing.assert_allclose(mug.pose[:2, 3], [1.4 - 0.25, 0.0])
    assert {"kitchen_table", "shelf"} <= {p.id for p in scene.fixed}
    assert scene.robot_start.end_effector == "gripper3"
    assert scene.robot_start.joints() == (["base_x", "base_y", "base_theta"], [0.0, 0.0, 0.0])


def test_kitchen_robot_start_is_collision_free_among_the_fixed_parts():
    from genom import convert
    from imap_robots import load
    from imap_robots.scene import Scene

    scene = scene_file.load(KITCHEN)
    obstacles = scene_file.to_obstacles(scene)
    assert [o[0] for o in obstacles] == [p.id for p in scene.fixed] and "mug" not in [o[0] for o in obstacles]
    assert all(o[3].shape == (4, 4) for o in obstacles)
    robot = load(scene.robot_start.end_effector)
    world = Scene(robot, obstacles)
    q = robot.neutral()
    assert world.free(q)
    q[robot.index["base_x"]] = 1.0   # driven into the living-room table: the obstacles are there
    assert not world.free(q)


def test_shelf_levels_rotated_supports_and_free_poses(tmp_path):
    path = write_scene(tmp_path, """
        fixed:
          - id: shelf
            xyz: [0.0, 0.0, 0.0]
            support: true
            boxes:
              - {box: [0.8, 0.4, 0.02], xyz: [0.0, 0.0, 0.11]}
              - {box: [0.8, 0.4, 0.02], xyz: [0.0, 0.0, 0.6]}
              - {box: [0.02, 0.4, 0.62], xyz: [-0.39, 0.0, 0.31]}
          - {id: table, box: [1.0, 0.5, 0.7], xyz: [2.0, 0.0, 0.35], yaw: 1.5707963267948966, support: true}
        objects:
          - {id: low, box: [0.05, 0.05, 0.1], on: shelf, level: 0}
          - {id: high, box: [0.05, 0.05, 0.1], on: shelf}
          - {id: turned, box: [0.05, 0.05, 0.1], on: table, xy: [0.4, 0.0], yaw: 0.5}
          - {id: free, box: [0.05, 0.05, 0.1], xyz: [0.5, 0.5, 1.0], rpy: [0.0, 1.5707963267948966, 0.0]}
        """)
    scene = scene_file.load(path)
    assert resting.support_heights(scene.part("shelf"), 0.0, 0.0) == pytest.approx([0.12, 0.61])
    assert world_vertices(scene.part("low"))[:, 2].min() == pytest.approx(0.12, abs=1e-6)
    assert world_vertices(scene.part("high"))[:, 2].min() == pytest.approx(0.61, abs=1e-6)
    turned = scene.part("turned")     # xy in the table's frame (turned 90 deg): 0.4 m along +y
    np.testing.assert_allclose(turned.pose[:3, 3], [2.0, 0.4, 0.75], atol=1e-6)
    assert math.atan2(turned.pose[1, 0], turned.pose[0, 0]) == pytest.approx(math.pi / 2 + 0.5)
    free = scene.part("free")
    np.testing.assert_allclose(free.pose[:3, 3], [0.5, 0.5, 1.0])
    np.testing.assert_allclose(free.pose[:3, 2], [1.0, 0.0, 0.0], atol=1e-12)  # pitch 90 deg: z onto +x
    assert trimesh.Trimesh(scene.part("shelf").vertices, scene.part("shelf").faces).is_watertight


def test_mesh_files_are_read_relative_to_the_scene_and_scaled(tmp_path):
    (tmp_path / "meshes").mkdir()
    trimesh.creation.box(extents=(0.1, 0.1, 0.2)).export(str(tmp_path / "meshes" / "block.stl"))
    path = write_scene(tmp_path, """
        fixed: [{id: t, box: [1, 1, 0.5], xyz: [0, 0, 0.25], support: true}]
        objects: [{id: block, source: meshes/block.stl, scale: 2.0, on: t, density: 800}]
        """)
    block = scene_file.load(path).part("block")
    assert block.source == "meshes/block.stl" and block.density == 800
    np.testing.assert_allclose(np.ptp(block.vertices, axis=0), [0.2, 0.2, 0.4])
    assert block.pose[2, 3] == pytest.approx(0.5 + 0.2, abs=1e-6)


@pytest.mark.parametrize("text, name, words", [
    ("objects: [{id: a, box: [0.1, 0.1, 0.1], on: nowhere}]", "objmod::bad_scene", "not a support"),
    ("fixed: [{id: t, box: [1, 1, 1], xyz: [0, 0, 0.5]}]\nobjects: [{id: a, box: [0.1, 0.1, 0.1], on: t}]",
     "objmod::bad_scene", "not a support"),
    ("fixed: [{id: t, box: [1, 1, 1], xyz: [0, 0, 0.5], support: true}]\n"
     "objects: [{id: a, box: [0.1, 0.1, 0.1], on: t, xy: [3, 0]}]", "objmod::bad_scene", "not over"),
    ("objects: [{id: a, box: [0.1, 0.1, 0.1], xzy: [0, 0, 1]}]", "objmod::bad_scene", "unknown key"),
    ("objects: [{id: a, box: [0.1, 0.1]}]", "objmod::bad_scene", "3 finite numbers"),
    ("objects: [{id: a, box: [0.1, 0.1, .nan]}]", "objmod::bad_scene", "3 finite numbers"),
    ("objects: [{id: a, box: [1, 1, 1]}, {id: a, box: [1, 1, 1]}]", "objmod::bad_scene", "twice"),
    ("objects: [{id: a, source: missing.stl}]", "objmod::unreadable_mesh", "no such file"),
    ("objects: [{id: a, source: 'ycb:999_nothing'}]", "objmod::unreadable_mesh", "YCB"),
    ("robot: {end_effector: claw}", "objmod::bad_scene", "end effector"),
    ("[1, 2", "objmod::unreadable_scene", ""),
])
def test_bad_scene_files_are_refused_with_a_named_exception(tmp_path, text, name, words):
    with pytest.raises(ObjmodError) as err:
        scene_file.load(write_scene(tmp_path, text))
    assert err.value.name == name and words in err.value.detail


@pytest.mark.parametrize("text, words", [
    ("objects: [{id: a, box: [1e308, 1e308, 1e308]}]", "a box needs three sizes"),
    ("objects: [{id: a, box: [0.1, 0.1, 0.1], xyz: [1e308, 0, 0]}]", "outside the workspace"),
    ("objects: [{id: 'a b', box: [0.1, 0.1, 0.1]}]", "object id"),
    ("objects: [{id: a, box: [0.1, 0.1, 0.1], density: 1e9}]", "density"),
    ("objects: [{id: a, box: [0.1, 0.1, 0.1], scale: 1e6}]", "scale"),
])
def test_scene_files_are_held_to_the_declared_limits(tmp_path, text, words):
    with pytest.raises(ObjmodError) as err:
        scene_file.load(write_scene(tmp_path, text))
    assert err.value.name == "objmod::bad_scene" and words in err.value.detail


def test_mesh_sources_are_refused_by_their_size_before_they_are_read(tmp_path):
    from objmod_node import mesh_source
    from objmod_node.limits import Limits

    from objmod_node import model

    garbage = tmp_path / "garbage.stl"                     # text of no encoding, no facet
    garbage.write_bytes(b"solid x\nfacet normal \xff\xfe garbage\n" * 50)
    with pytest.raises(ObjmodError) as err:
        model.build("g", "garbage.stl", *mesh_source.read(str(garbage)))
    assert err.value.name in ("objmod::unreadable_mesh", "objmod::empty_mesh"), err.value.detail
    huge = tmp_path / "huge.stl"                           # sparse: 65 MB that are never read
    with open(huge, "wb") as f:
        f.truncate(65_000_000)
    with pytest.raises(ObjmodError) as err:
        mesh_source.read(str(huge))
    assert err.value.name == "objmod::too_large" and "65000000 bytes" in err.value.detail
    block = tmp_path / "block.stl"                         # binary STL: 12 triangles in its header
    trimesh.creation.box(extents=(0.1, 0.1, 0.1)).export(str(block))
    with pytest.raises(ObjmodError) as err:
        mesh_source.read(str(block), limits=Limits(max_faces=10))
    assert err.value.name == "objmod::too_large" and "12 triangles" in err.value.detail
    with pytest.raises(ObjmodError) as err:
        mesh_source.read("ycb:025_mug", limits=Limits(max_faces=1000))   # read, then counted
    assert err.value.name == "objmod::too_large"
    assert len(mesh_source.read(str(block))[1]) == 12
    for source in ("box:1e308,1e308,1e308", "box:0,1,1", "box:1,1", "box:nan,1,1"):
        with pytest.raises(ObjmodError) as err:
            mesh_source.read(source)
        assert err.value.name == "genom::bad_input", source


# the world model (plain) --------------------------------------------------------------------------
def box_model(id="cube", size=(0.06, 0.06, 0.06), pose=None, fixed=False):
    from objmod_node import mesh_source, model

    return model.build(id, "box", *mesh_source.box(size), pose=pose, density=1000.0, fixed=fixed)


def translation(x, y, z):
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


def test_mass_properties_of_a_box_are_the_analytic_ones():
    m = box_model(size=(0.1, 0.2, 0.3))
    mass = 1000.0 * 0.1 * 0.2 * 0.3
    assert m.mass == pytest.approx(mass)
    np.testing.assert_allclose(np.diag(m.inertia), mass / 12 * np.array([0.13, 0.1, 0.05]), rtol=1e-9)
    np.testing.assert_allclose(m.moments, sorted(mass / 12 * np.array([0.13, 0.1, 0.05])), rtol=1e-9)
    np.testing.assert_allclose(np.abs(m.axes[:, 0]), [0, 0, 1], atol=1e-9)  # smallest moment: long axis


def test_attached_object_follows_the_tool_and_refusals_change_nothing():
    from objmod_node.world import World

    world = World()
    world.load(box_model(pose=translation(1.0, 0.0, 0.75)))
    world.load(box_model("table", (1, 1, 0.7), translation(1, 0, 0.35), fixed=True))
    tool = translation(1.0, 0.0, 0.85)
    offset = world.attach("cube", tool)
    np.testing.assert_allclose(offset[:3, 3], [0, 0, -0.1])
    turned = translation(0.5, 0.5, 1.0)
    turned[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    assert world.follow(turned) == ["cube"]
    np.testing.assert_allclose(world.get("cube").pose, turned @ offset)
    assert world.follow(turned) == []                  # not moved: nothing to republish
    before = {k: v.pose.copy() for k, v in world.models.items()}
    for call, name in [(lambda: world.set_pose("cube", np.eye(4)), "objmod::attached"),
                       (lambda: world.load(box_model()), "objmod::attached"),
                       (lambda: world.replace([]), "objmod::attached"),
                       (lambda: world.attach("cube", tool), "objmod::attached"),
                       (lambda: world.attach("table", tool), "objmod::fixed"),
                       (lambda: world.detach("table"), "objmod::not_attached"),
                       (lambda: world.set_pose("ghost", np.eye(4)), "objmod::unknown_object")]:
        with pytest.raises(ObjmodError) as err:
            call()
        assert err.value.name == name
    assert {k: v.pose.tolist() for k, v in world.models.items()} == {k: v.tolist() for k, v in before.items()}
    np.testing.assert_allclose(world.detach("cube"), turned @ offset)
    assert world.follow(np.eye(4)) == [] and world.attached == {}


# the module, across processes (imap up graphs/objmod.yaml: the kitchen scene at start) -----------
@pytest.fixture(scope="module")
def objmod_graph():
    from helpers import Graph

    with Graph(os.path.join(ROOT, "graphs", "objmod.yaml")) as graph:
        yield graph


@pytest.fixture(scope="module")
def state_pub(client):
    """A /qarm/state publisher on a node of its own, never spun: destroying an entity of the
    client's node while its executor thread waits would break that thread."""
    from rclpy.node import Node
    from sensor_msgs.msg import JointState

    from helpers import LATCHED

    node = Node(f"objmod_test_qarm_{os.getpid()}")
    yield node.create_publisher(JointState, "/qarm/state", LATCHED)
    node.destroy_node()


def poster(client, where=lambda m: True, timeout=10.0):
    from imap_interfaces.msg import Objects

    return client.latest(Objects, "/objmod/objects", timeout, where)


def by_id(msg):
    return {o.id: o for o in msg.objects}


def pose_of(o):
    from genom import convert

    return convert.pose_matrix(o.pose)


def world_summary(msg):
    return {o.id: np.round(pose_of(o), 9).tolist() for o in msg.objects}


def reload_kitchen(client):
    from imap_interfaces.srv import Detach, LoadScene

    client.call(Detach, "/objmod/detach", id="mug")   # in case a test left it attached
    reply = client.call(LoadScene, "/objmod/load_scene", path=KITCHEN)
    assert reply.success, reply.detail
    return reply


def test_scene_at_start_reaches_a_late_subscriber_with_mass_properties(objmod_graph, client):
    objects = by_id(poster(client))
    assert {"living_table", "kitchen_table", "shelf", "mug"} <= set(objects)
    table, mug = objects["living_table"], objects["mug"]
    assert table.fixed and table.support and not mug.fixed and not mug.support
    assert len(mug.mesh.triangles) > 16000 and mug.source == "ycb:025_mug"
    assert 0.01 < mug.mass < 1.0 and mug.principal_moments[0] > 0
    lowest = min(p.z for p in mug.mesh.vertices) + mug.pose.position.z
    assert lowest == pytest.approx(0.72, abs=1e-5)
    assert table.mass == pytest.approx(500 * 0.8 * 0.8 * 0.72)


def test_load_object_and_set_pose_republish_the_world(objmod_graph, client, tmp_path):
    from geometry_msgs.msg import Pose
    from imap_interfaces.srv import LoadObject, SetObjectPose

    reload_kitchen(client)
    trimesh.creation.box(extents=(0.05, 0.05, 0.1)).export(str(tmp_path / "block.stl"))
    pose = Pose()
    pose.position.x, pose.position.z = 1.3, 0.77
    reply = client.call(LoadObject, "/objmod/load_object", id="block", source=str(tmp_path / "block.stl"),
                        pose=pose, density=1000.0)
    assert reply.success, reply.detail
    assert reply.object.mass == pytest.approx(1000 * 0.05 * 0.05 * 0.1)
    objects = by_id(poster(client, lambda m: "block" in by_id(m)))
    assert objects["block"].pose.position.x == pytest.approx(1.3) and "mug" in objects
    pose.position.y = 0.2
    assert client.call(SetObjectPose, "/objmod/set_object_pose", id="block", pose=pose).success
    moved = by_id(poster(client, lambda m: "block" in by_id(m) and by_id(m)["block"].pose.position.y > 0.1))
    assert moved["block"].pose.position.x == pytest.approx(1.3)
    np.testing.assert_array_equal(pose_of(moved["mug"]), pose_of(objects["mug"]))  # the others stay


def test_a_pose_change_writes_the_light_poses_poster_and_not_the_meshes_poster(objmod_graph, client):
    """Posters stay small (issue 14): /objmod/poses has no mesh and is written at every change;
    /objmod/meshes (flat arrays, by id and revision) only when a model changes; /objmod/objects
    stays whole, its two mesh forms the same."""
    from geometry_msgs.msg import Pose
    from rclpy.serialization import serialize_message

    from genom import convert
    from imap_interfaces.msg import Objects
    from imap_interfaces.srv import SetObjectPose

    reload_kitchen(client)

    def move_can(y):
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z, pose.orientation.w = 1.15, y, 0.77, 1.0
        assert client.call(SetObjectPose, "/objmod/set_object_pose", id="soup_can", pose=pose).success
        return client.latest(Objects, "/objmod/poses",
                             where=lambda m: abs(by_id(m)["soup_can"].pose.position.y - y) < 1e-9)

    poses = move_can(-0.3)
    revision = by_id(poses)["mug"].revision
    meshes = client.latest(Objects, "/objmod/meshes", where=lambda m: by_id(m)["mug"].revision == revision)
    whole = by_id(poster(client, lambda m: by_id(m)["mug"].revision == revision))["mug"]
    light, flat = by_id(poses)["mug"], by_id(meshes)["mug"]
    assert not light.vertices and not light.triangles and not light.mesh.vertices
    assert len(serialize_message(poses)) < 20_000 < 300_000 < len(serialize_message(meshes))
    assert not flat.mesh.vertices and len(flat.triangles) == 3 * 16384
    v, f = convert.mesh_of(flat)
    for other in (convert.mesh_of(whole), convert.mesh_arrays(whole.mesh)):
        np.testing.assert_array_equal(other[0], v)
        np.testing.assert_array_equal(other[1], f)
    assert light.mass == flat.mass == whole.mass and light.pose == whole.pose
    move_can(-0.1)
    again = client.latest(Objects, "/objmod/meshes")
    assert again.header.stamp == meshes.header.stamp                  # not written again


def test_attached_mug_follows_the_published_robot_state_until_detached(objmod_graph, client, state_pub):
    from sensor_msgs.msg import JointState

    from imap_interfaces.srv import Attach, Detach
    from genom import convert
    from imap_robots import load

    reload_kitchen(client)
    robot = load("gripper3")
    q = robot.neutral()
    state_pub.publish(JointState(name=list(robot.names), position=q.tolist()))
    time.sleep(0.3)
    mug0 = pose_of(by_id(poster(client))["mug"])
    reply = client.call(Attach, "/objmod/attach", id="mug")
    assert reply.success, reply.detail
    offset = convert.pose_matrix(reply.object_in_tool)
    np.testing.assert_allclose(robot.frame_pose(q, "tool") @ offset, mug0, atol=1e-9)

    q1 = q.copy()
    q1[robot.index["base_x"]] += 0.5
    q1[robot.index["j1"]] += 0.4
    state_pub.publish(JointState(name=list(robot.names), position=q1.tolist()))
    expected = robot.frame_pose(q1, "tool") @ offset
    followed = poster(client, lambda m: np.allclose(pose_of(by_id(m)["mug"]), expected, atol=1e-6))
    assert by_id(followed)["living_table"].pose == by_id(poster(client))["living_table"].pose
    held = by_id(followed)["mug"]                      # the poster says it is held, and how
    assert held.attached and not by_id(followed)["soup_can"].attached
    np.testing.assert_allclose(convert.pose_matrix(held.pose_in_tool), offset, atol=1e-9)

    reply = client.call(Detach, "/objmod/detach", id="mug")
    assert reply.success, reply.detail
    np.testing.assert_allclose(convert.pose_matrix(reply.pose), expected, atol=1e-6)
    q2 = q1.copy()
    q2[robot.index["base_x"]] -= 0.3
    state_pub.publish(JointState(name=list(robot.names), position=q2.tolist()))
    time.sleep(0.5)                                   # several follow periods: the mug stays
    np.testing.assert_allclose(pose_of(by_id(poster(client))["mug"]), expected, atol=1e-6)
    assert not by_id(poster(client))["mug"].attached


def test_refusals_leave_the_world_unchanged_and_the_module_running(objmod_graph, client, state_pub, tmp_path):
    from geometry_msgs.msg import Pose
    from sensor_msgs.msg import JointState

    from imap_interfaces.srv import Attach, Detach, LoadObject, LoadScene, SetObjectPose

    reload_kitchen(client)
    (tmp_path / "flat.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n")
    (tmp_path / "empty.stl").write_text("solid x\nendsolid x\n")
    (tmp_path / "bad.yaml").write_text("objects: [{id: mug, source: 'ycb:025_mug'}, {id: x, box: [1, 1]}]\n")
    (tmp_path / "garbage.stl").write_bytes(b"solid x\nfacet normal \xff\xfe garbage\n" * 50)
    with open(tmp_path / "huge.stl", "wb") as f:
        f.truncate(65_000_000)                          # sparse: refused by its size, never read
    nan, far, flat_quat, tiny_quat, zero_quat = Pose(), Pose(), Pose(), Pose(), Pose()
    nan.position.x = float("nan")
    far.position.x = 1e308
    flat_quat.orientation.w = 2.0
    tiny_quat.orientation.w, tiny_quat.orientation.x = 1e-200, 1e-200   # its norm underflows
    zero_quat.orientation.w = 0.0
    before = world_summary(poster(client))
    refused = [
        (LoadObject, "load_object", dict(id="mug", source=str(tmp_path / "missing.stl")), "objmod::unreadable_mesh"),
        (LoadObject, "load_object", dict(id="mug", source="ycb:000_nothing"), "objmod::unreadable_mesh"),
        (LoadObject, "load_object", dict(id="mug", source=str(tmp_path / "empty.stl")), "objmod::empty_mesh"),
        (LoadObject, "load_object", dict(id="mug", source=str(tmp_path / "flat.obj")), "objmod::no_volume"),
        (LoadObject, "load_object", dict(id="mug", source="ycb:025_mug", pose=nan), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="", source="ycb:025_mug"), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="mug", source=str(tmp_path / "garbage.stl")), "objmod::empty_mesh"),
        (LoadObject, "load_object", dict(id="mug", source=str(tmp_path / "huge.stl")), "objmod::too_large"),
        (LoadObject, "load_object", dict(id="mug", source="box:1e308,1e308,1e308"), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="mug", source="box:0.1,0.1,0.1", scale=1e300), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="my mug", source="box:0.1,0.1,0.1"), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="x" * 1000, source="box:0.1,0.1,0.1"), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="mug", source="ycb:025_mug", pose=tiny_quat), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="mug", source="ycb:025_mug", pose=zero_quat), "genom::bad_input"),
        (LoadObject, "load_object", dict(id="kitchen_table", source="box:0.1,0.1,0.1"), "objmod::fixed"),
        (SetObjectPose, "set_object_pose", dict(id="kitchen_table"), "objmod::fixed"),
        (SetObjectPose, "set_object_pose", dict(id="mug", pose=far), "genom::bad_input"),
        (SetObjectPose, "set_object_pose", dict(id="mug", pose=flat_quat), "genom::bad_input"),
        (Detach, "detach", dict(id="mug", set_pose=True, pose=far), "genom::bad_input"),
        (LoadScene, "load_scene", dict(path=str(tmp_path / "bad.yaml")), "objmod::bad_scene"),
        (LoadScene, "load_scene", dict(path=str(tmp_path / "none.yaml")), "objmod::unreadable_scene"),
        (SetObjectPose, "set_object_pose", dict(id="ghost"), "objmod::unknown_object"),
        (SetObjectPose, "set_object_pose", dict(id="mug", pose=nan), "genom::bad_input"),
        (Attach, "attach", dict(id="living_table"), "objmod::fixed"),
        (Detach, "detach", dict(id="mug"), "objmod::not_attached"),
    ]
    for srv, name, fields, exception in refused:
        reply = client.call(srv, f"/objmod/{name}", **fields)
        assert (reply.success, reply.exception) == (False, exception), (name, fields, reply.detail)
    state_pub.publish(JointState(name=["base_x"], position=[0.0]))
    time.sleep(0.3)
    assert client.call(Attach, "/objmod/attach", id="mug").success
    for srv, name, fields in [(SetObjectPose, "set_object_pose", dict(id="mug")),
                              (LoadObject, "load_object", dict(id="mug", source="box:0.1,0.1,0.1")),
                              (LoadScene, "load_scene", dict(path=KITCHEN)),
                              (Attach, "attach", dict(id="mug"))]:
        reply = client.call(srv, f"/objmod/{name}", **fields)
        assert (reply.success, reply.exception) == (False, "objmod::attached"), (name, reply.detail)
    assert client.call(Detach, "/objmod/detach", id="mug").success
    assert world_summary(poster(client)) == before


def test_a_publish_built_before_a_detach_is_not_written_after_it():
    """Two publishes at once (the follow task's, the detach's): the latched /objmod/objects ends with
    the later world, the object let go. The first publish is held inside its write; the detach's runs
    meanwhile (in the old code it finished first and the follow task's stale 'attached' came last)."""
    import threading
    from types import SimpleNamespace

    from rclpy.clock import Clock, ClockType

    from objmod_node import node as objmod

    written, in_write, go, detached = [], threading.Event(), threading.Event(), threading.Event()

    def write(poster, msg):
        if poster == "objects" and any(o.id == "cube" for o in msg.objects):
            if threading.current_thread().name == "follow":
                in_write.set()
                assert go.wait(30)
            written.append(next(o.attached for o in msg.objects if o.id == "cube"))

    clock = Clock(clock_type=ClockType.SYSTEM_TIME)
    fake_node = SimpleNamespace(get_clock=lambda: clock, count_subscribers=lambda topic: 1,
                                get_fully_qualified_name=lambda: "/objmod")
    params = SimpleNamespace(scene="", qarm="qarm", qarm2="qarm2", end_effector="gripper3", end_effector2="gripper3",
                             max_faces=100000, max_file_bytes=10**8)
    c = SimpleNamespace(params=params, module=SimpleNamespace(node=fake_node), write=write)
    ids = objmod.init(c)
    ids.world.load(box_model(pose=translation(1.0, 0.0, 0.75)))
    ids.world.attach("cube", translation(1.0, 0.0, 0.85))

    def let_go():
        with ids.lock:
            ids.world.detach("cube")
        objmod.publish(c)
        detached.set()

    follow = threading.Thread(target=objmod.publish, args=(c,), name="follow")
    follow.start()
    assert in_write.wait(30)
    detach = threading.Thread(target=let_go, name="detach")
    detach.start()
    detached.wait(2.0)      # the old code wrote the detach's poster here; the fixed one waits its turn
    go.set()
    follow.join(30)
    detach.join(30)
    assert written[-1] is False and written == [True, False]
