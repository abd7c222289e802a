"""RG_op's manipulation graph search (gp_node.regrasp) on hand-countable cases, then on a real cube
with the real robot (no ROS)."""
import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from gp_node import regrasp

# A cube's six grasps, named by their approach direction (the tool's Z) in the object frame.
APPROACH = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}
NAMES = list(APPROACH)


def pose(rotvec_deg=(0, 0, 0), xyz=(0, 0, 0)):
    p = np.eye(4)
    p[:3, :3] = Rotation.from_rotvec(np.radians(rotvec_deg)).as_matrix()
    p[:3, 3] = xyz
    return p


START = pose(xyz=(1.0, 0.0, 0.75))
GOAL = pose((-90, 0, 0), (0.0, 1.5, 0.75))            # its +z face towards +y (into a shelf)
FACES = [(0, 0, 0), (90, 0, 0), (-90, 0, 0), (180, 0, 0), (0, 90, 0), (0, -90, 0)]   # the six faces down
SITE = (1.0, 0.5, 0.75)


def cube_graph(rule_elsewhere):
    """Placements: the start, the goal, the cube's six faces at one site; grasps: the six
    approaches. A node is valid at the goal when its approach is world +y (a shelf open on one
    side), elsewhere when rule_elsewhere(world approach) holds."""
    poses = np.array([START, GOAL] + [pose(f, SITE) for f in FACES])
    goal = np.zeros(len(poses), bool)
    goal[1] = True
    calls = []

    def valid(i, j):
        calls.append((i, j))
        world = poses[i][:3, :3] @ np.array(APPROACH[NAMES[j]], float)
        return world[1] > 0.9 if goal[i] else rule_elsewhere(world)
    return poses, goal, valid, calls


def not_from_below(a):
    return a[2] < 0.5


def from_above(a):
    return a[2] < -0.5


def test_the_cube_needs_exactly_one_intermediate_placement():
    """At the start the only grasp the goal accepts (+z) comes from below: no direct transfer.
    Put down with -z pointing... any face where +z is free, regrasp with +z, place in the shelf.
    The shortest object path puts it down already turned as at the goal (face 2 at the site)."""
    poses, goal, valid, calls = cube_graph(not_from_below)
    found = regrasp.search(poses, goal, 6, valid, radius=0.05)
    assert found.path is not None, found.reason
    transfers = [(a, b) for a, b in zip(found.path[:-1], found.path[1:]) if a[0] != b[0]]
    assert len(transfers) == 2                                  # two steps, one re-placement
    (start, g1), (mid, g1b), (mid2, g2), (end, g2b) = found.path
    assert start == 0 and end == 1 and mid == mid2 == 2 + FACES.index((-90, 0, 0))
    assert g1 == g1b and g2 == g2b == NAMES.index("+z") and g1 != g2
    assert valid(0, g1) and valid(mid, g1) and valid(mid, g2) and valid(1, g2)
    assert len(calls) == len(set(calls)) + 4                    # each node validated once (+ the 4 above)
    c = found.counts
    assert c.placements == 8 and c.grasps == 6 and c.explored < 8 * 6 and c.valid <= c.explored


def test_a_direct_transfer_is_preferred_to_any_regrasp():
    poses, goal, valid, _ = cube_graph(not_from_below)
    poses[0] = pose((90, 0, 0), START[:3, 3])                   # +z now horizontal (-y): no longer from below
    found = regrasp.search(poses, goal, 6, valid, radius=0.05)
    assert found.path == [(0, NAMES.index("+z")), (1, NAMES.index("+z"))]


def test_no_path_is_said_with_what_was_explored():
    """Only grasps from above anywhere but the goal: the start holds -z only, which is from above
    again only with the cube as it is (face 0); +z, the goal's grasp, is from above only upside down
    (face 3), where nothing else holds it. Counted by hand: 6 start nodes (-z is the last), 5 goal
    nodes (+z is the fifth), 7 transfers of -z (to the goal and the six faces), 5 regrasps on face
    0: 23 explored, 3 valid (start -z, goal +z, face 0 -z); edges: those 7 + 5, and face 0's
    transfers of -z to the five faces not yet popped."""
    poses, goal, valid, calls = cube_graph(from_above)
    found = regrasp.search(poses, goal, 6, valid, radius=0.05)
    assert found.path is None and found.reason == "the graph holds no path"
    assert (found.counts.explored, found.counts.valid) == (23, 3) and len(calls) == 23
    assert found.counts.edges == 7 + 5 + 5


def test_no_grasp_at_the_goal_ends_the_search_at_once():
    poses, goal, valid, calls = cube_graph(not_from_below)
    found = regrasp.search(poses, goal, 6, lambda i, j: False if goal[i] else valid(i, j), radius=0.05)
    assert found.path is None and "at the goal" in found.reason
    assert found.counts.explored == 1 + 6 and found.counts.edges == 0   # the first start node, the six at the goal


def test_the_time_budget_is_kept():
    poses, goal, valid, _ = cube_graph(not_from_below)
    found = regrasp.search(poses, goal, 6, valid, deadline=0.0)
    assert found.path is None and found.reason == "the time budget ran out"


# the real thing: a 6 cm cube on a table, the gripper on the whole robot ------------------------------
@pytest.fixture(scope="module")
def cube_world():
    from imap_core.mesh_check import checked_mesh
    from gp_node.planner import ObjectModel
    from imap_robots import load

    cube, _ = checked_mesh(*(lambda m: (m.vertices, m.faces))(trimesh.creation.box((0.06, 0.06, 0.06))))
    model = ObjectModel.build(cube)
    table = trimesh.creation.box((0.8, 0.8, 0.72))
    table_pose = pose(xyz=(1.2, 0.0, 0.36))
    obstacles = [("table", table.vertices, table.faces, table_pose)]
    supports = {"table": table.vertices + table_pose[:3, 3]}
    robot = load("gripper3")
    return robot, model, obstacles, supports, regrasp.Graph(robot, model, obstacles, seed=1)


def test_a_cube_has_six_placements_at_a_site_and_grasps_from_every_side(cube_world):
    _, model, _, supports, graph = cube_world
    top, polygon = regrasp.sp.support_top(supports["table"])
    assert top == pytest.approx(0.72)
    assert len(regrasp.site_places(model, graph.stable, "table", top, polygon, (1.0, 0.0), yaws=(0.0,))) == 6
    assert len(regrasp.site_places(model, graph.stable, "table", top, polygon, (1.0, 0.0))) == 24
    assert len(regrasp.site_places(model, graph.stable, "table", top, polygon, (2.0, 0.0))) == 0     # off the table
    approaches = {tuple(np.round(f[:3, 2])) for f in graph.frames}
    assert len(approaches) == 6 and len(graph.frames) == regrasp.SET_SIZE


def test_the_cube_turned_on_the_table_and_the_steps_reach_their_grasps(cube_world):
    """From upright to lying on its side 20 cm away; every step's configurations hold the tool at
    the grasp (1 mm) and are free by the independent coal check."""
    from dense_check import Independent
    from gp_node import motions

    robot, model, obstacles, supports, graph = cube_world
    start = pose(xyz=(0.95, 0.0, 0.72 + 0.03))
    target = pose((90, 0, 0), (0.95, 0.2, 0.72 + 0.03))
    steps, counts = regrasp.plan(graph, start, supports, target=target)
    # the fewest re-placements within this grasp set (SG_op's, sampled: other seeds' sets give 1 to 3)
    assert 1 <= len(steps) <= 4 and counts.valid >= 2 * len(steps) and counts.seconds > 0
    np.testing.assert_allclose(steps[-1].place.pose, target, atol=1e-9)
    assert all(s.place.support == "table" for s in steps)
    picked_at = start
    for s in steps:
        in_tool = np.linalg.inv(s.grasp.frame) @ picked_at
        np.testing.assert_allclose(robot.frame_pose(s.grasp.configuration), s.grasp.frame, atol=1e-3)
        lifted = s.place.pose.copy()
        lifted[2, 3] += regrasp.RELEASE_HEIGHT
        np.testing.assert_allclose(robot.frame_pose(s.release) @ in_tool, lifted, atol=1e-3)
        assert not Independent(robot, obstacles).collisions(s.grasp.configuration)
        pre = s.grasp.configuration.copy()               # PP_op's straight approach, fingers pre-shaped
        pre[robot.finger_idx] = motions.preshape(robot, pre[robot.finger_idx])
        line = motions.approach_ends(robot, pre, pre, motions.APPROACH)
        assert line[0] is not None and not any(Independent(robot, obstacles).collisions(q) for q in line)
        held = ("cube", model.mesh.vertices, model.mesh.faces, in_tool)
        assert not Independent(robot, obstacles, held).collisions(s.release)
        picked_at = s.place.pose
    again, counts2 = regrasp.plan(graph, start, supports, target=target)      # the graph is kept
    assert counts2.checked == 0 and len(again) == len(steps)


def test_the_graphs_are_kept_per_object_revision_and_obstacle_poses_no_mesh_hashed(monkeypatch):
    """Graphs.get keys a graph by the object's key in gP's world model (ObjMod's (id, revision)) and
    the obstacles' keys and poses: the held object moving, or its arrays replaced by equal ones, keep
    the graph; a new revision, an obstacle moved or another seed build a new one."""
    from types import SimpleNamespace

    built = []
    monkeypatch.setattr(regrasp, "Graph", lambda robot, model, obstacles, seed: built.append(obstacles) or object())
    robot = SimpleNamespace(end_effector="gripper3")

    def obj(key, at=0.0):
        p = pose(xyz=(at, 0, 0))
        return SimpleNamespace(key=key, pose=p, obstacle=lambda: (key[0], np.zeros((3, 3)), np.zeros((1, 3)), p))
    graphs = regrasp.Graphs()
    table = obj(("table", 1))
    first = graphs.get(robot, None, obj(("box", 2)), {"table": table})
    assert graphs.get(robot, None, obj(("box", 2), at=0.5), {"table": obj(("table", 1))}) is first
    assert graphs.get(robot, None, obj(("box", 3)), {"table": table}) is not first        # a new mesh
    assert graphs.get(robot, None, obj(("box", 2)), {"table": obj(("table", 1), 0.1)}) is not first   # moved
    assert graphs.get(robot, None, obj(("box", 2)), {"table": table}, seed=1) is not first
    assert graphs.builds == len(built) == 4 and built[0][0][0] == "table"
