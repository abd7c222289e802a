"""SG_op's and RG_op's collision filter along the approach line (gp_node.approach_line), and why the
gripper can take the upright YCB mug by no sequence of grasps and placements (issue 12): its foot,
the only band narrow enough for the gripper, is reached from above only through the wider body, from
the side only with the palm in the table, from below only through the table (no ROS)."""
import os

import coal
import numpy as np
import pytest
import trimesh

from gp_node import approach_line, regrasp
from gp_node.force_closure import li_force_closure
from gp_node.gripper3 import R_F
from gp_node.hand_obstacles import COLLIDES, FREE, UNKNOWN
from gp_node.motions import APPROACH
from gp_node.planner import ObjectModel, candidate_batches
from gp_node.reach import HandChecker
from imap_core.mesh_check import checked_mesh
from imap_robots import collision, load
from imap_robots import params as P
from objmod_node.scene_file import load as load_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def kitchen():
    scene = load_scene(os.path.join(ROOT, "scenes", "kitchen.yaml"))
    mug = next(p for p in scene.objects if p.id == "mug")
    fixed = [p for p in scene.objects if p.fixed]
    obstacles = [(p.id, p.vertices, p.faces, p.pose) for p in scene.objects if p.id != "mug"]
    supports = {p.id: p.vertices @ p.pose[:3, :3].T + p.pose[:3, 3] for p in fixed if p.support}
    mesh, _ = checked_mesh(mug.vertices, mug.faces)
    return load("gripper3"), ObjectModel.build(mesh), mug.pose, obstacles, supports


def test_the_line_goes_back_along_the_tool_z_from_the_grasp_to_the_pre_grasp():
    frame = np.eye(4)
    frame[:3, :3] = trimesh.transformations.rotation_matrix(0.7, (1, 1, 0))[:3, :3]
    frame[:3, 3] = (1.0, 0.2, 0.8)
    line = approach_line.line_frames(frame[None])[0]
    assert len(line) == approach_line.SAMPLES
    np.testing.assert_allclose(line[0], frame)
    np.testing.assert_allclose(line[-1][:3, 3], frame[:3, 3] - APPROACH * frame[:3, 2])
    np.testing.assert_allclose(line[:, :3, :3], np.repeat(frame[None, :3, :3], len(line), 0))
    step = np.diff(line[:, :3, 3], axis=0)
    np.testing.assert_allclose(np.linalg.norm(step, axis=1), APPROACH / (len(line) - 1))


def test_grasps_of_the_mug_free_at_the_grasp_sweep_through_it_on_the_way_in(kitchen):
    """The first candidates (the mass centre's frames) that pass the hand test at the grasp: some hold
    the mug's foot from above, their fingertips then pass through its body on the way in (checked
    with trimesh: a fingertip sphere's centre inside the mug or nearer its surface than its radius)."""
    robot, model, pose, obstacles, _ = kitchen
    c = next(candidate_batches(robot, model))
    c = c.take(c.valid)
    c = c.take(li_force_closure(c.points, c.normals, 0.5))
    others = [(collision.mesh_bvh(v, f), collision.transform(p)) for _, v, f, p in obstacles]
    hand = HandChecker(robot, [(model.bvh, collision.transform(pose))] + others, obstacles)
    at_grasp = [k for k in range(len(c.valid)) if hand.free(pose @ c.frames[k], c.fingers[k])]
    refused = [k for k in at_grasp if not approach_line.line_free(hand, pose @ c.frames[k], c.fingers[k],
                                                                   hand.obstacles)]
    assert at_grasp and refused
    tips = [i for i, s in enumerate(hand.shapes) if isinstance(s, coal.Sphere)]
    mesh = trimesh.Trimesh(model.mesh.vertices, model.mesh.faces)
    for k in refused[:5]:
        joints = approach_line.preshaped(robot, c.fingers[k][None])[0]
        rel = hand.placements(joints)
        centres = np.array([(f @ rel[i])[:3, 3] for f in approach_line.line_frames(c.frames[k][None])[0]
                            for i in tips])                               # object frame
        inside = mesh.contains(centres)
        near = np.abs(trimesh.proximity.signed_distance(mesh, centres)) < R_F
        assert (inside | near).any(), k



def test_the_vectorised_line_test_agrees_with_coal_on_the_obstacles(kitchen):
    """Every candidate's line against the table and the room: the planes' COLLIDES and FREE are coal's."""
    robot, model, pose, obstacles, _ = kitchen
    c = next(candidate_batches(robot, model))
    others = [(collision.mesh_bvh(v, f), collision.transform(p)) for _, v, f, p in obstacles]
    hand = HandChecker(robot, [(model.bvh, collision.transform(pose))] + others, obstacles)
    frames = pose @ c.frames
    states = approach_line.line_states(hand, frames, c.fingers)
    assert (states == COLLIDES).any() and (states == FREE).any()
    for k in np.flatnonzero(states != UNKNOWN)[::7]:
        assert approach_line.line_free(hand, frames[k], c.fingers[k], others) == (states[k] == FREE), k


def test_the_gripper_opens_too_little_for_the_mugs_body_and_rg_op_has_no_first_grasp(kitchen):
    robot, model, pose, obstacles, supports = kitchen
    v = model.mesh.vertices
    gap = 2 * (P.GRIPPER3_STROKE[1] - R_F)                      # the widest the fingertips open: 8 cm
    body = v[v[:, 2] > v[:, 2].min() + 0.03]                    # 3 cm above its foot
    angles = np.linspace(0, np.pi, 36, endpoint=False)
    axes = np.stack([np.cos(angles), np.sin(angles)], 1)
    widths = np.ptp(body[:, :2] @ axes.T, axis=0)               # across every horizontal closing axis
    assert widths.min() > gap
    graph = regrasp.Graph(robot, model, obstacles, seed=1)
    assert graph.grasps
    with pytest.raises(regrasp.NoRegrasp) as e:
        regrasp.plan(graph, pose, supports, support="kitchen_table", near=(0.0, 1.75), start_base=np.zeros(3))
    assert "holds the object where it is" in e.value.detail and e.value.counts.valid == 0
