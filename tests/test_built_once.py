"""What a request reuses instead of rebuilding (issues 13, 17): an obstacle's coal geometry by its
mesh content (the other robot's links, every request), an object model's decomposition (IGP_op)."""
import numpy as np
import trimesh

from gp_node import double_grasp, lien_amato
from gp_node.planner import ObjectModel
from imap_robots import collision, load


def test_the_same_mesh_gives_the_same_coal_geometry():
    box, bar = trimesh.creation.box((0.1, 0.2, 0.3)), trimesh.creation.box((0.1, 0.2, 0.31))
    a = collision.solid(box.vertices, box.faces)
    assert collision.solid(box.vertices.copy(), box.faces.copy()) is a        # by content, not by array
    assert collision.solid(bar.vertices, bar.faces) is not a
    assert collision.held_bvh(box.vertices, box.faces) is not a             # a held object: its surface BVH
    assert isinstance(a, type(collision.solid(bar.vertices, bar.faces)))


def test_a_second_double_grasp_on_the_same_model_does_not_decompose_it_again(monkeypatch):
    calls = []
    decompose = lien_amato.decompose
    monkeypatch.setattr(lien_amato, "decompose", lambda *a, **k: calls.append(1) or decompose(*a, **k))
    robot = load("gripper3")
    model = ObjectModel.build(trimesh.creation.box((0.06, 0.06, 0.30)))
    first = double_grasp.plan_double(robot, robot, model, np.eye(4), seed=0)
    second = double_grasp.plan_double(robot, robot, model, np.eye(4), seed=0)
    assert first[0] is not None and len(calls) == 1
    assert first[2][0] is second[2][0]                      # the same component, not a new one
    assert np.allclose(first[0].frame, second[0].frame)     # same seed, same grasps
