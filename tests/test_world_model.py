"""gP's world model (gp_node.world): ObjMod's objects described once per (id, revision), the
mass properties taken as ObjMod published them; and imap_core's mesh check counting every
defective edge. In-process, no graph."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import trimesh

from gp_node import codels as gp
from gp_node import node as gp_module
from gp_node.world import WorldModel
from imap_core.mesh_check import checked_mesh, defective_edges
from imap_interfaces.msg import Objects
from imap_interfaces.srv import PlanGraspSet
from imap_robots import collision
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


def _sg_op(world, objects):
    """gP's SG_op codel on an in-process world model (no graph): a hand-alone grasp set of the box."""
    req = PlanGraspSet.Request(object_id="box", free_hand=True, max_grasps=1000)   # every candidate
    a = SimpleNamespace(req=req, rep=PlanGraspSet.Response(), ids=SimpleNamespace(world=world),
                        read={"objects": objects, "state": None}.get, write=lambda name, msg: None,
                        params=SimpleNamespace(**gp_module.component.parameters))   # gP's defaults
    gp.plan_grasp_set(a)
    return a.rep


def test_a_second_request_on_the_same_world_does_not_rebuild_the_obstacle_geometry(monkeypatch):
    built = []   # every coal BVH or hull made from a mesh
    for name in ("mesh_bvh", "solid"):
        make = getattr(collision, name)
        monkeypatch.setattr(collision, name, lambda v, f, make=make: built.append(len(f)) or make(v, f))
    box = trimesh.creation.box((0.05, 0.05, 0.12))
    wall_mesh = trimesh.creation.box((0.02, 0.4, 0.4))
    obj = objmod_model.build("box", "box:0.05,0.05,0.12", box.vertices, box.faces)
    far, near = np.eye(4), np.eye(4)
    far[:3, 3], near[:3, 3] = (0.5, 0.0, 0.0), (0.045, 0.0, 0.0)   # near: in the way of most grasps
    wall = objmod_model.build("wall", "box:0.02,0.4,0.4", wall_mesh.vertices, wall_mesh.faces, far, fixed=True)
    world = WorldModel()
    first = _sg_op(world, poster(obj, wall))
    assert first.grasps and world.obstacle_builds == 1 and len(built) == 2    # the box's BVH, the wall's
    geometry = world.objects["wall"].geometry
    again = _sg_op(world, poster(obj, wall))
    assert world.obstacle_builds == 1 and len(built) == 2 and world.objects["wall"].geometry is geometry
    assert [g.grasp_frame for g in again.grasps] == [g.grasp_frame for g in first.grasps]
    # moved (same revision): the geometry is placed at its new pose, not rebuilt
    moved = _sg_op(world, poster(obj, wall.moved(near)))
    assert world.obstacle_builds == 1 and len(built) == 2 and world.objects["wall"].geometry is geometry
    assert moved.counts.collision_free < first.counts.collision_free              # it is where it was moved
    # a new mesh (a new revision): rebuilt
    _sg_op(world, poster(obj, objmod_model.build("wall", "box:0.02,0.4,0.4", wall_mesh.vertices,
                                                 wall_mesh.faces, far, fixed=True)))
    assert world.obstacle_builds == 2 and len(built) == 3 and world.objects["wall"].geometry is not geometry


def test_a_request_mesh_is_checked_and_built_once():
    box = trimesh.creation.box((0.05, 0.04, 0.12))
    world = WorldModel()
    a, _ = world.mesh_model(box.vertices, box.faces)
    b, _ = world.mesh_model(box.vertices.copy(), box.faces.copy())
    assert a is b and world.builds == 1


def test_a_mesh_too_large_for_its_mass_properties_is_bad_input():
    """Finite vertices 5e148 m out (a fuzzed request): their volume integrals overflow (an infinite
    inertia, whose eigenvalues do not converge). Refused by name, before any integral; a 1 km mesh
    is still a mesh."""
    import pytest

    from imap_core.mesh_check import MAX_COORDINATE, MeshError

    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    corners = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(MeshError) as e:
        checked_mesh(5e148 * corners, tet)
    assert e.value.name == "genom::bad_input" and "beyond" in e.value.detail
    mesh, _ = checked_mesh(MAX_COORDINATE * corners, tet)
    assert mesh.volume > 0


def test_every_edge_without_two_triangles_is_counted_defective():
    a = trimesh.creation.box((1, 1, 1))
    b = a.copy()
    b.apply_translation((1, 1, 0))          # touching a along one vertical edge: 4 triangles there
    both = trimesh.util.concatenate([a, b])
    both.merge_vertices()
    assert defective_edges(both) == 1
    _, note = checked_mesh(both.vertices, both.faces)
    assert note.startswith("repaired partly: 1 open or non-manifold edges")


def test_a_held_object_is_where_gps_own_state_of_its_holder_puts_it_not_where_objmod_last_wrote_it():
    """ObjMod follows the holder a poster later: a request sent as the motion ends (the receiver's PP_op
    after the giver's carry) saw the can where it was during the carry (stop 24's CI failure). gP places
    it at its leader's tool from its own /qarm/state, as ObjMod will once it has followed."""
    from genom import convert
    from gp_node import inputs
    from imap_robots import load
    from objmod_node.node import _tool_pose

    robot = load("gripper3")
    box = trimesh.creation.box((0.05, 0.04, 0.12))
    obj = objmod_model.build("box", "box:0.05,0.04,0.12", box.vertices, box.faces)
    in_tool = np.eye(4)
    in_tool[:3, 3] = (0.0, 0.0, 0.08)
    msg = MessageCache().model_msg(obj, in_tool, holders={"qarm": in_tool})   # ObjMod's pose: where it rested
    q = robot.neutral()
    q[robot.arm_idx] = (0.3, 0.6, -1.2, 0.2, 0.9, -0.4)                        # the holder where it is now
    state = convert.joint_state(robot, q)
    a = SimpleNamespace(req=SimpleNamespace(robot=""), ids=SimpleNamespace(world=WorldModel()),
                        read={"objects": Objects(objects=[msg]), "state": state}.get)
    held = inputs.world(a)["box"]
    np.testing.assert_allclose(held.pose, _tool_pose(robot, state) @ in_tool, atol=1e-9)
    assert np.linalg.norm(held.pose[:3, 3] - obj.pose[:3, 3]) > 0.1             # not ObjMod's stale pose
    free = MessageCache().model_msg(obj)                                        # not held: ObjMod's pose
    a.read = {"objects": Objects(objects=[free]), "state": state}.get
    np.testing.assert_allclose(inputs.world(a)["box"].pose, obj.pose)
