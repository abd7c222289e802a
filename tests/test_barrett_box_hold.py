"""The Barrett hand on a standing box (the YCB sugar box's size, 45 x 92 x 176 mm): F1 and F2 stand
at +-25 mm along the hand's X, so a grasp holds best against gravity when their pair straddles the
mass centre (barrett.mass_centred) and each link touches the face with its centre line, the middle
of the patch a flat link presses (barrett._centre_line; a tie between the link's edges used to put
both contacts on the same side, 11 mm off). bench/hold.py shows what it changes in simulation."""
import numpy as np
import pytest
import trimesh

from gp_node.barrett import mass_centred
from gp_node.planner import ObjectModel, plan
from imap_core.mesh_check import checked_mesh
from imap_robots import load


@pytest.fixture(scope="module")
def box():
    mesh = trimesh.creation.box((0.045, 0.092, 0.176))
    mesh.apply_translation((0.01, -0.02, 0.088))
    return ObjectModel.build(checked_mesh(mesh.vertices, mesh.faces)[0])


def test_mass_centred_moves_each_frame_along_its_x_onto_the_mass_centre():
    rng = np.random.default_rng(2)
    frames = np.repeat(np.eye(4)[None], 50, 0)
    frames[:, :3, :3] = np.linalg.qr(rng.normal(size=(50, 3, 3)))[0]
    frames[:, :3, 3] = rng.normal(size=(50, 3)) * 0.05
    centre = np.array([0.01, -0.02, 0.03])
    moved = mass_centred(frames, centre)
    local = lambda f: np.einsum("nji,nj->ni", f[:, :3, :3], centre - f[:, :3, 3])  # noqa: E731
    assert np.abs(local(moved)[:, 0]).max() < 1e-12                       # the centre on the YZ plane
    np.testing.assert_allclose(local(moved)[:, 1:], local(frames)[:, 1:], atol=1e-12)
    np.testing.assert_array_equal(moved[:, :3, :3], frames[:, :3, :3])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_barrett_pairs_straddle_the_mass_centre_of_a_box(box, seed):
    grasps, _ = plan(load("barrett"), box, np.eye(4), free_hand=True, seed=seed)
    assert len(grasps) >= 5
    for g in grasps[:5]:
        pair = g.contacts[:2].mean(0) - box.inertia.center
        assert abs(pair @ g.frame[:3, 0]) < 0.001, g.contacts
        # the two links flat on the same face: their contacts 50 mm apart, at the bases' spacing
        assert abs(np.linalg.norm(g.contacts[0] - g.contacts[1]) - 0.05) < 0.002
    assert grasps[0].quality_hold > 0.3      # it was 0.19-0.20, with the pair 11 mm to one side
