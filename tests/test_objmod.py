"""ObjMod: scene files (plain loader), the world model, and the module across processes."""
import math
import os
import textwrap

import numpy as np
import pytest
import trimesh

from objmod_node import scene_file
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
    assert scene_file.support_heights(scene.part("shelf"), 0.0, 0.0) == pytest.approx([0.12, 0.61])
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
