"""The Barrett hand on the upright YCB mug (issue 12): its open fingers (inner angle 0, where Alg. 10
starts closing and where fingm opens them to let go) must be clear of the object. barrett.open_overlaps
tells it for every candidate frame by rays across the links' sections, approach_line.release_free in
coal for a grasp; the whole-robot planner keeps only grasps the hand can let go (no ROS)."""
import os

import numpy as np
import pytest

from gp_node import approach_line, barrett
from gp_node.nonconvex import plan_by_parts
from gp_node.planner import ObjectModel
from gp_node.reach import HandChecker
from imap_core.mesh_check import checked_mesh
from imap_robots import collision, load
from objmod_node.scene_file import load as load_scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
WALL = 0.044          # m from the mug's axis: inside its wall (outer radius 46.5 mm, 4.5 mm thick)


@pytest.fixture(scope="module")
def kitchen():
    robot = load("barrett")
    scene = load_scene(os.path.join(ROOT, "scenes", "kitchen.yaml"))
    mug = next(p for p in scene.objects if p.id == "mug")
    obstacles = [(p.id, p.vertices, p.faces, p.pose) for p in scene.objects if p.id != "mug"]
    model = ObjectModel.build(checked_mesh(mug.vertices, mug.faces)[0])
    return robot, model, mug.pose, obstacles


def _from_above(model, f3_at: float, height: float) -> np.ndarray:
    """A hand frame (object frame) pointing down, F3 (at -50 mm along the hand's Y) `f3_at` m from the
    mug's axis along +Y, the tool `height` m above the mug's foot."""
    lo, hi = model.mesh.bounds
    axis = np.array([hi[0] - (hi[1] - lo[1]) / 2, (lo[1] + hi[1]) / 2])   # the body's axis (the handle is at -X)
    frame = np.eye(4)
    frame[:3, :3] = np.column_stack([(-1, 0, 0), (0, 1, 0), (0, 0, -1)])
    frame[:3, 3] = (axis[0], axis[1] + f3_at + 0.05, height)
    return frame


def test_open_fingers_standing_in_the_mugs_wall_neither_close_nor_let_go(kitchen):
    robot, model, _, _ = kitchen
    hand = HandChecker(robot, [(model.bvh, collision.transform(np.eye(4)))])
    fingers = np.array([0.0, 0.3, 0.3, 0.3])
    in_wall = _from_above(model, WALL, 0.05)          # F3, straight down, through the rim into the wall
    above = _from_above(model, WALL, 0.35)            # the same 30 cm higher: the fingers end above the rim
    assert barrett.open_overlaps(model.caster, np.array([in_wall, above]), robot, 0.0).tolist() == [True, False]
    assert not barrett.contacts(model.caster, in_wall[None], robot, 0.0).valid[0]
    assert not approach_line.release_free(hand, in_wall, fingers, hand.obstacles)
    assert approach_line.release_free(hand, above, fingers, hand.obstacles)


def test_open_overlaps_flags_only_open_hands_coal_finds_in_the_mug(kitchen):
    """Every frame of the planner's later batch (from above, standing off) the rays flag has its open
    hand in the mug for coal (a ray across a link's section lies in the link)."""
    robot, model, _, _ = kitchen
    from gp_node.frames import support_frame_batches

    frames = next(support_frame_batches(model.inertia, model.extents, model.mesh.vertices, np.array([0, 0, -1.0]),
                                        tip_clearance=0.0, rng=np.random.default_rng(0)))
    frames = barrett.standoff_frames(frames, model)
    flagged = barrett.open_overlaps(model.caster, frames, robot, 0.0)
    assert flagged.any() and not flagged.all()
    hand = HandChecker(robot, [(model.bvh, collision.transform(np.eye(4)))])
    opened = robot.barrett_joints(0.0, np.zeros(3))
    for k in np.flatnonzero(flagged)[::25]:
        assert hand.hits(frames[k], opened, hand.obstacles), k


def test_the_barrett_hands_grasps_of_the_upright_mug_let_it_go(kitchen):
    """Whole robot, in the kitchen, as SG_op plans them (OD_op's components when the whole gives none):
    grasps are found from above (the later frames), and opened at each grasp and back along its line
    the hand is clear of the mug."""
    robot, model, pose, obstacles = kitchen
    grasps, counts, _ = plan_by_parts(robot, model, pose, obstacles, method="inertial_axes", seed=1, collect=3,
                                      start=np.zeros(3))
    assert grasps, counts.summary()
    hand = HandChecker(robot, [(model.bvh, collision.transform(pose))])
    for g in grasps:
        assert g.configuration is not None and g.frame[2, 2] < -0.5           # approached from above
        assert approach_line.release_free(hand, g.frame, g.fingers, hand.obstacles)
