"""gP's world model (gp_node.world): ObjMod's objects described once per (id, revision), the
mass properties taken as ObjMod published them; and imap_core's mesh check counting every
defective edge. In-process, no graph."""
from __future__ import annotations

import numpy as np
import trimesh

from gp_node.world import WorldModel
from imap_core.mesh_check import checked_mesh, defective_edges
from imap_interfaces.msg import Objects
from objmod_node import model as objmod_model
from objmod_node.msgs import MessageCache


def poster(*models):
    cache = MessageCache()
    return Objects(objects=[cache.model_msg(m) for m in models])


def test_a_second_request_on_the_same_object_does_not_rebuild_its_model():
    box = trimesh.creation.box((0.05, 0.04, 0.12))
    obj = objmod_model.build("box", "box:0.05,0.04,0.12", box.vertices, box.faces)
    world = WorldModel()
    first = world.update(poster(obj))["box"]
    model, _ = world.model(first)
    assert world.builds == 1
    np.testing.assert_allclose(model.inertia.center, obj.center)    # ObjMod's, as published
    np.testing.assert_allclose(model.inertia.axes, obj.axes)
    moved = np.eye(4)
    moved[:3, 3] = (1.0, 2.0, 0.5)
    again = world.update(poster(obj.moved(moved)))["box"]            # a new pose: same revision
    assert again is first and world.model(again)[0] is model and world.builds == 1
    np.testing.assert_allclose(again.pose, moved)
    bigger = trimesh.creation.box((0.06, 0.04, 0.12))                # a new mesh: a new revision
    rebuilt = world.update(poster(objmod_model.build("box", "box:0.06,0.04,0.12", bigger.vertices, bigger.faces)))
    new_model, _ = world.model(rebuilt["box"])
    assert world.builds == 2 and new_model is not model
    assert np.isclose(np.ptp(new_model.mesh.vertices[:, 0]), 0.06)


def test_a_request_mesh_is_checked_and_built_once():
    box = trimesh.creation.box((0.05, 0.04, 0.12))
    world = WorldModel()
    a, _ = world.mesh_model(box.vertices, box.faces)
    b, _ = world.mesh_model(box.vertices.copy(), box.faces.copy())
    assert a is b and world.builds == 1


def test_every_edge_without_two_triangles_is_counted_defective():
    a = trimesh.creation.box((1, 1, 1))
    b = a.copy()
    b.apply_translation((1, 1, 0))          # touching a along one vertical edge: 4 triangles there
    both = trimesh.util.concatenate([a, b])
    both.merge_vertices()
    assert defective_edges(both) == 1
    _, note = checked_mesh(both.vertices, both.faces)
    assert note.startswith("repaired partly: 1 open or non-manifold edges")
