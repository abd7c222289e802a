"""qarm's motions and xarm's time planner, as plain functions: limits, straight segments."""
import numpy as np
import pytest

from imap_robots import load
from qarm_sim_node import motion as M
from xarm_node.planner import plan


def sampled(m, dt=0.002):
    ts = np.append(np.arange(0, m.duration, dt), m.duration)
    q, qd = zip(*(m.sample(t) for t in ts))
    return ts, np.array(q), np.array(qd)


def test_trapezoid_synchronised_within_limits():
    q0, q1 = np.zeros(3), np.array([1.0, -0.2, 0.0])
    vmax, amax = np.array([0.5, 0.5, 0.5]), np.array([1.0, 1.0, 1.0])
    m = M.trapezoid(q0, q1, [0, 1, 2], vmax, amax)
    assert m.duration == pytest.approx(1.0 / 0.5 + 0.5 / 1.0)  # D/v + v/a for the longest joint
    ts, q, qd = sampled(m)
    np.testing.assert_allclose(q[-1], q1)
    assert np.all(np.abs(qd) <= vmax + 1e-9)
    acc = np.diff(qd, axis=0) / np.diff(ts)[:, None]
    assert np.all(np.abs(acc) <= amax * 1.01)
    assert np.allclose(q[:, 2], 0.0)


def test_deceleration_stops_within_the_acceleration_limit():
    m = M.deceleration(np.zeros(2), np.array([1.0, -0.5]), np.array([2.0, 2.0]))
    assert m.duration == pytest.approx(0.5)
    np.testing.assert_allclose(m.final, [0.25, -0.125])
    _, _, qd = sampled(m)
    np.testing.assert_allclose(qd[-1], 0.0, atol=1e-9)


def test_drive_follows_the_turn_drive_turn_legs():
    robot = load("gripper3")
    q0 = robot.neutral()
    m = M.drive(q0, (1.0, 1.0, 0.0), robot.base_idx, 0.5, 0.8, 1.0, 1.5)
    _, q, qd = sampled(m)
    b = robot.base_idx
    np.testing.assert_allclose(q[-1][b], (1.0, 1.0, 0.0), atol=1e-9)
    lateral = -np.sin(q[:, b[2]]) * qd[:, b[0]] + np.cos(q[:, b[2]]) * qd[:, b[1]]
    assert np.abs(lateral).max() < 1e-9
    assert np.abs(q[:, b[2]]).max() == pytest.approx(np.pi / 4, abs=1e-6)


@pytest.fixture
def path():
    robot = load("gripper3")
    q0 = robot.neutral()
    q1, q2 = q0.copy(), q0.copy()
    q1[robot.arm_idx] = (0.3, 0.4, -1.2, 0.2, -1.0, 0.1)   # same IK branch as the neutral pose
    q2[robot.arm_idx] = (-0.2, 0.2, -1.4, -0.3, -0.8, 0.5)
    q3 = q2.copy()
    q3[robot.base_idx] = (0.5, -0.4, 0.3)
    return robot, np.array([q0, q1, q2, q3])


def test_plan_respects_position_speed_and_acceleration_limits(path):
    robot, configs = path
    p = plan(robot, configs, robot.vmax, robot.amax)
    assert robot.within_limits(p.positions).all()
    dt = np.diff(p.times)
    assert np.all(dt > 0)
    speed = np.abs(np.diff(p.positions, axis=0)) / dt[:, None]
    assert np.all(speed <= robot.vmax * 1.001)
    assert np.all(np.abs(p.velocities) <= robot.vmax * 1.001)
    acc = np.abs(np.diff(p.velocities, axis=0)) / dt[:, None]
    assert np.all(acc <= robot.amax * 1.001)
    np.testing.assert_allclose(p.positions[0], configs[0], atol=1e-9)
    np.testing.assert_allclose(p.positions[-1], configs[-1], atol=1e-9)
    np.testing.assert_allclose(p.velocities[[0, -1]], 0.0, atol=1e-6)


def test_plan_keeps_the_tool_on_straight_segments(path):
    robot, configs = path
    p = plan(robot, configs, robot.vmax, robot.amax)
    assert p.cartesian_segments == 2 and p.joint_segments == 0
    assert p.max_deviation < 1e-3
    # the tool passes through each configuration's pose: an independent check on the samples
    data = robot.data()
    tips = np.array([robot.frame_pose(q, "tool", data)[:3, 3] for q in p.positions])
    for q in configs[1:3]:
        target = robot.frame_pose(q, "tool", data)[:3, 3]
        assert np.linalg.norm(tips - target, axis=1).min() < 1e-6


def test_slower_speed_scale_takes_longer(path):
    robot, configs = path
    fast = plan(robot, configs[:2], robot.vmax, robot.amax, 1.0)
    slow = plan(robot, configs[:2], robot.vmax, robot.amax, 0.25)
    assert slow.duration == pytest.approx(4.0 * fast.duration, rel=0.02)  # a time scaling


def test_a_change_of_ik_branch_falls_back_to_joint_interpolation(path):
    robot, configs = path
    flipped = configs[1].copy()
    flipped[robot.arm_idx] = (0.3, 0.4, 1.2, 0.2, 1.0, 0.1)  # elbow and wrist on the other side
    p = plan(robot, np.array([configs[0], flipped]), robot.vmax, robot.amax)
    assert p.cartesian_segments == 0 and p.joint_segments == 1
    np.testing.assert_allclose(p.positions[-1], flipped, atol=1e-9)


def test_a_short_straight_line_is_timed_in_closed_form_within_the_limits():
    """A 2-point segment of 0.009 rad (the human hand-over's carry: toppra found it 'not controllable')
    and a long one: rest to rest, every joint within MARGIN of its speed and acceleration limits, ending
    at the goal; the triangle's and the trapezoid's durations by hand."""
    import numpy as np

    from xarm_node.timing import MARGIN, line_trajectory
    vmax, amax = np.array([1.0, 2.0]), np.array([2.0, 2.0])
    t, q, qd = line_trajectory(np.zeros(2), np.array([1.0, 0.5]), vmax, amax, 0.001)
    ta = MARGIN * 1.0 / (MARGIN * 2.0)                       # joint 0 limits: cruise at 0.97 after 0.5 s
    assert abs(t[-1] - (2 * ta + (1.0 - MARGIN * 2.0 * ta * ta) / (MARGIN * 1.0))) < 1e-9
    np.testing.assert_allclose(q[-1], [1.0, 0.5]) and np.testing.assert_allclose(qd[[0, -1]], 0.0, atol=1e-9)
    assert np.all(np.abs(qd) <= MARGIN * vmax + 1e-9)
    assert np.all(np.abs(np.diff(qd, axis=0) / np.diff(t)[:, None]) <= MARGIN * amax + 1e-6)
    a = np.array([1.325, -1.0309, 1.1085, 0.4947, -0.8402, -1.0976])
    b = np.array([1.325, -1.0309, 1.1085, 0.4947, -0.8314, -1.0913])
    t, q, qd = line_trajectory(a, b, np.full(6, 1.0), np.full(6, 2.0), 0.001)
    assert abs(t[-1] - 2 * np.sqrt((b - a)[4] / (MARGIN * 2.0))) < 1e-6    # a triangle: it never cruises
    np.testing.assert_allclose(q[-1], b)
