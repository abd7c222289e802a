"""hand_obstacles' vectorised verdicts (the hand against the obstacles' hull planes, with a bounding-
sphere prefilter) against coal, an independent check: COLLIDES only where coal finds a collision,
FREE only where it finds none, and an obstacle across the room decides nothing but FREE."""
import coal
import numpy as np
import trimesh

from gp_node.hand_obstacles import COLLIDES, FREE, UNKNOWN
from gp_node.reach import HandChecker, finger_joints
from imap_robots import collision, load


def _pose(xyz):
    p = np.eye(4)
    p[:3, 3] = xyz
    return p


def _random_hands(n, seed=1):
    rng = np.random.default_rng(seed)
    frames = np.repeat(np.eye(4)[None], n, 0)
    frames[:, :3, :3] = [trimesh.transformations.random_rotation_matrix(rng.random(3))[:3, :3] for _ in range(n)]
    frames[:, :3, 3] = rng.uniform((0.6, -0.3, 0.65), (1.0, 0.3, 0.95), (n, 3))
    return frames, rng.uniform(0.0, 0.04, (n, 2))


def _agree_with_coal(robot, hand, meshes, frames, fingers) -> dict:
    """Every COLLIDES is a collision by coal (or a geometry inside a solid), every FREE none."""
    states = hand.obstacle_states(frames, fingers)
    bvhs = [(collision.mesh_bvh(v, f), collision.transform(p)) for _, v, f, p in meshes]
    solids = [trimesh.Trimesh(v, f).apply_transform(p) for _, v, f, p in meshes]
    req = coal.CollisionRequest()
    seen = {COLLIDES: 0, UNKNOWN: 0, FREE: 0}
    for frame, f, state in zip(frames, fingers, states):
        seen[state] += 1
        rel = hand.placements(finger_joints(robot, f))
        # coal tests a mesh's surface: a geometry wholly inside the solid table touches no triangle
        hits = any(coal.collide(g, collision.transform(frame @ t), b, tb, req, coal.CollisionResult())
                   for g, t in zip(hand.shapes, rel) for b, tb in bvhs) or \
            any(m.contains((frame @ rel[:, :, 3].T).T[:, :3]).any() for m in solids)
        if state == COLLIDES:
            assert hits, frame
        if state == FREE:
            assert not hits, frame
    return seen


def test_verdicts_agree_with_coal_near_and_far():
    robot = load("gripper3")
    table, can = trimesh.creation.box((0.8, 1.2, 0.72)), trimesh.creation.cylinder(0.035, 0.1, sections=24)
    far = trimesh.creation.icosphere(2, 0.1)
    meshes = [("table", table.vertices, table.faces, _pose((1.0, 0.0, 0.36))),
              ("can", can.vertices, can.faces, _pose((0.8, 0.0, 0.77))),
              ("far", far.vertices, far.faces, _pose((-3.0, 2.0, 0.5)))]
    hand = HandChecker(robot, [], meshes)
    frames, fingers = _random_hands(400)
    seen = _agree_with_coal(robot, hand, meshes, frames, fingers)
    assert seen[COLLIDES] > 20 and seen[FREE] > 20, seen     # both verdicts exercised
    # the far sphere alone: every candidate FREE of it (the prefilter), as coal says
    alone = HandChecker(robot, [], meshes[2:])
    assert (alone.obstacle_states(frames, fingers) == FREE).all()


def test_a_wall_whose_bounding_sphere_holds_the_hands():
    """A room's wall (5.8 m long): every hand lies in its bounding sphere, so the sphere prefilter
    decides nothing; its face plane clears the hands away from it (one product for all), and the
    verdicts still agree with coal for the hands that reach it."""
    robot = load("gripper3")
    wall = trimesh.creation.box((0.1, 5.8, 2.0))
    meshes = [("wall", wall.vertices, wall.faces, _pose((1.1, 0.25, 1.0)))]      # its face at x = 1.05
    hand = HandChecker(robot, [], meshes)
    frames, fingers = _random_hands(400, seed=2)
    seen = _agree_with_coal(robot, hand, meshes, frames, fingers)
    assert seen[COLLIDES] > 10 and seen[FREE] > 200, seen
    centre, radius = hand.convex.planes[0][3:]
    assert (np.linalg.norm(frames[:, :3, 3] - centre, axis=1) < radius).all()   # inside its sphere
