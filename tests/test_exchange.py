"""Exchange configurations of the hand-over (thesis 2.4.1, Alg. 6): both chains closed, nothing in
collision by an independent coal check, the human receiver's workspace, no exchange when the robots
cannot meet, the roadmap reused."""
import itertools

import coal
import numpy as np
import pinocchio as pin
import pytest
import trimesh

from gp_node.double_grasp import plan_double
from gp_node.exchange import ExchangeRoadmap, Side, exchange_configurations, manipulability
from gp_node.planner import ObjectModel
from gp_node.reach import finger_joints
from imap_robots import collision, load
from imap_robots.human import FRONT, REACH, Human

TABLE = (0.6, 0.6, 0.72)


def tf(pose):
    return coal.Transform3s(pose[:3, :3].copy(), pose[:3, 3].copy())


def placed(robot, q):
    """[(joint name, coal geometry, 4x4 world pose)] of the robot's collision geometry at q."""
    data = robot.data()
    collision.place_geometries(robot, q, data)
    return [(robot.model.names[g.parentJoint], g.geometry, data.geom.oMg[i].homogeneous)
            for i, g in enumerate(robot.geom.geometryObjects)]


def collide(a, b) -> bool:
    """a, b: [(name, coal geometry, 4x4 pose)]: any pair in contact (coal, every pair)."""
    req = coal.CollisionRequest()
    return any(coal.collide(ga, tf(pa), gb, tf(pb), req, coal.CollisionResult())
               for (_, ga, pa), (_, gb, pb) in itertools.product(a, b))


def without_hand(robot, parts):
    hand = set(robot.finger_names) | {"j6"}
    return [p for p in parts if p[0] not in hand]


@pytest.fixture(scope="module")
def bar():
    """A 30 cm bar and IGP_op's two grasps on it (object frame)."""
    robot = load("gripper3")
    mesh = trimesh.creation.box((0.04, 0.04, 0.30))
    first, second, *_ = plan_double(robot, robot, ObjectModel.build(mesh), np.eye(4))
    assert first is not None
    return robot, mesh, first, second


def sides(bar, giver_base, receiver):
    robot, _, first, second = bar
    giver = Side(robot, first.frame, giver_base, finger_joints(robot, first.fingers))
    if isinstance(receiver, Human):
        return giver, Side(receiver, second.frame)
    return giver, Side(robot, second.frame, receiver, finger_joints(robot, second.fingers))


def table():
    box = trimesh.creation.box(TABLE)
    pose = np.eye(4)
    pose[:3, 3] = (1.0, 0.0, TABLE[2] / 2)
    return ("table", box.vertices, box.faces, pose), [("table", coal.Box(*TABLE), pose)]


def check_closed(robot, q, tool_world):
    fk = robot.frame_pose(q, "tool")
    assert np.linalg.norm(fk[:3, 3] - tool_world[:3, 3]) < 1e-3
    assert np.linalg.norm(fk[:3, :3] - tool_world[:3, :3]) < 1e-3
    assert robot.within_limits(q)[0] and not robot.collisions(q)


def test_robot_to_robot_configurations_close_both_chains_and_are_collision_free(bar):
    robot, mesh, first, second = bar
    giver, receiver = sides(bar, (0.0, 0.0, 0.0), (2.0, 0.0, np.pi))
    obstacle, world = table()
    out = exchange_configurations(mesh, giver, receiver, [obstacle], radius=1.0, keep=5, seed=3)
    assert len(out.configurations) == 5 and out.counts.valid == 5
    assert out.counts.giver_collides + out.counts.receiver_collides > 0      # the table is in the way
    obj = [("object", collision.mesh_bvh(mesh.vertices, mesh.faces), None)]
    for c in out.configurations:
        check_closed(robot, c.giver, c.object_pose @ first.frame)
        check_closed(robot, c.receiver, c.object_pose @ second.frame)
        assert np.allclose(c.receiver_hand, c.object_pose @ second.frame)
        parts = placed(robot, c.giver), placed(robot, c.receiver)
        held = [(n, g, c.object_pose) for n, g, _ in obj]
        for part in parts:
            assert not collide(part, world)
            assert not collide(without_hand(robot, part), held)
        assert not collide(held, world)
        assert not collide(*parts)
        for q, side in ((c.giver, giver), (c.receiver, receiver)):
            assert np.hypot(*(q[robot.base_idx][:2] - side.base[:2])) <= 1.0 + 1e-9
    costs = [c.cost for c in out.configurations]
    assert costs == sorted(costs)
    again = exchange_configurations(mesh, giver, receiver, [obstacle], radius=1.0, keep=5, seed=3)
    assert all(np.array_equal(a.giver, b.giver) for a, b in zip(out.configurations, again.configurations))


def test_the_receiver_s_approach_and_the_giver_s_retreat_are_clear_of_the_other_robot_and_the_table(bar):
    """The straight motions the exchange executes (motions.ends): the receiver's pre-shaped approach
    and the giver's opened retreat, APPROACH back along their tools' Z, 1 cm apart: the tool on that
    line (FK), each robot free of the table and itself and of the other robot at the exchange, every
    pair of geometries checked (this file's own coal loop)."""
    from gp_node.motions import APPROACH, line_from, preshape
    from imap_robots.fingertip_placement import opened
    robot, mesh, first, second = bar
    giver, receiver = sides(bar, (0.0, 0.0, 0.0), (2.0, 0.0, np.pi))
    obstacle, world = table()
    out = exchange_configurations(mesh, giver, receiver, [obstacle], radius=1.0, keep=3, seed=5)
    assert out.configurations
    f = robot.finger_idx
    for c in out.configurations:
        for mover, still, fingers in ((c.receiver, c.giver, preshape), (c.giver, c.receiver, None)):
            q = mover.copy()
            q[f] = preshape(robot, q[f]) if fingers else opened(robot, q)[f]
            tool = robot.frame_pose(q, "tool")
            line = line_from(robot, q, -APPROACH * tool[:3, 2])
            assert line is not None and len(line) >= 9
            other = placed(robot, still)
            for p in line:
                back = tool[:3, 3] - robot.frame_pose(p, "tool")[:3, 3]
                assert np.linalg.norm(np.cross(back, tool[:3, 2])) < 1e-3 and -1e-3 <= back @ tool[:3, 2] <= APPROACH + 1e-3
                parts = placed(robot, p)
                assert not robot.collisions(p) and not collide(parts, world) and not collide(parts, other)


def test_robot_to_human_presents_the_object_in_front_of_the_human_in_reach(bar):
    robot, mesh, first, _ = bar
    human = Human((1.3, 0.2, np.pi))
    giver, receiver = sides(bar, (0.0, 0.0, 0.0), human)
    out = exchange_configurations(mesh, giver, receiver, radius=1.0, keep=5, seed=1)
    assert len(out.configurations) == 5 and out.configurations[0].receiver is None
    body = human.body()
    obj = [("object", collision.mesh_bvh(mesh.vertices, mesh.faces), None)]
    for c in out.configurations:
        check_closed(robot, c.giver, c.object_pose @ first.frame)
        hand = c.receiver_hand
        assert np.allclose(hand, c.object_pose @ receiver.grasp) and human.reachable(hand)[0]
        palm = human.palm_centres(hand)[0]
        assert REACH[0] <= np.linalg.norm(palm - human.shoulder) <= REACH[1]
        assert (palm - human.world[:3, 3]) @ human.forward >= FRONT                # in front of the body
        giver_parts = placed(robot, c.giver)
        assert not collide(giver_parts, human.hand(hand))                          # hand and arm apart
        assert not collide(giver_parts, body)
        assert not collide(body, [(n, g, c.object_pose) for n, g, _ in obj])
    # the human's workspace alone: behind the back, out of reach
    behind = out.configurations[0].receiver_hand.copy()
    behind[:3, 3] = human.shoulder - 0.4 * human.forward
    far = behind.copy()
    far[:3, 3] = human.shoulder + 1.0 * human.forward
    assert not human.reachable(np.stack([behind, far])).any()


def test_no_exchange_when_the_robots_cannot_meet_gives_the_counts(bar):
    _, mesh, *_ = bar
    giver, receiver = sides(bar, (0.0, 0.0, 0.0), (20.0, 0.0, np.pi))
    out = exchange_configurations(mesh, giver, receiver, radius=0.5, seed=0)
    assert out.configurations == [] and out.counts.valid == 0
    assert out.counts.sampled > 0 and out.counts.outside_workspaces == out.counts.sampled
    assert f"{out.counts.sampled} object poses sampled" in out.counts.summary()
    with pytest.raises(ValueError):
        exchange_configurations(mesh, receiver, Side(Human(), np.eye(4)), radius=-1.0)
    with pytest.raises(ValueError):
        exchange_configurations(mesh, Side(Human(), np.eye(4)), receiver)
    with pytest.raises(ValueError):
        Side(giver.agent, np.eye(4), (0.0, 0.0, 0.0), np.zeros(5))                 # the gripper has 2
    with pytest.raises(ValueError):
        Side(giver.agent, np.full((4, 4), np.nan), (0.0, 0.0, 0.0))


def test_the_roadmap_answers_the_next_request_in_the_scene(bar):
    robot, mesh, *_ = bar
    giver, receiver = sides(bar, (0.0, 0.0, 0.0), (2.0, 0.0, np.pi))
    roadmap = ExchangeRoadmap()
    first = exchange_configurations(mesh, giver, receiver, keep=4, seed=0, roadmap=roadmap)
    assert first.counts.from_roadmap == 0 and len(first.configurations) == 4
    second = exchange_configurations(mesh, giver, receiver, keep=4, seed=7, roadmap=roadmap)
    assert second.counts.from_roadmap == 4 and second.counts.sampled == 0
    assert [c.cost for c in second.configurations] == [c.cost for c in first.configurations]
    moved, _ = sides(bar, (0.6, 0.0, 0.0), (2.0, 0.0, np.pi))                 # the giver came closer
    third = exchange_configurations(mesh, moved, receiver, keep=4, radius=0.3, seed=1, roadmap=roadmap)
    for c in third.configurations:
        assert np.hypot(*(c.giver[robot.base_idx][:2] - moved.base[:2])) <= 0.3 + 1e-9


def test_manipulability_is_yoshikawas_measure_of_the_pinocchio_jacobian():
    robot = load("gripper3")
    rng = np.random.default_rng(0)
    arms = rng.uniform(-1.5, 1.5, (5, 6))
    data = robot.data()
    for arm, w in zip(arms, manipulability(arms)):
        q = robot.neutral()
        q[robot.arm_idx] = arm
        jac = pin.computeFrameJacobian(robot.model, data.model, q, robot.tool_frame, pin.LOCAL_WORLD_ALIGNED)
        jac = jac[:, robot.arm_idx]
        assert w == pytest.approx(np.sqrt(np.linalg.det(jac @ jac.T)), rel=1e-6, abs=1e-9)
