"""Abort during motion (issue 14): qarm's stop codel brakes within the declared acceleration limits
(imap_robots Robot.amax), read from the /qarm/state samples of a real qarm process: the speed falls to
zero no faster than the limit, without reversing, and the arm comes to rest within the braking
distance v^2 / (2 a_max) of every sample after the abort; the motion ends short of its target."""
from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest
import yaml
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from helpers import Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
UP_WAIT = 300.0
TOL = 1e-6    # rad, rad/s: the samples are float64 of the simulated motion
pytestmark = pytest.mark.timeout(600)


def _qarm_graph(tmp_path) -> str:
    with open(os.path.join(ROOT, "graphs", "robot.yaml")) as f:
        qarm = yaml.safe_load(f)["modules"]["qarm"]
    path = tmp_path / "qarm.yaml"
    path.write_text(yaml.safe_dump({"modules": {"qarm": qarm}}))
    return str(path)


def _stamp(m) -> float:
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def test_abort_during_a_goto_brakes_within_the_acceleration_limits_and_the_braking_distance(client, tmp_path):
    from imap_interfaces.msg import GenomState
    from imap_interfaces.srv import AbortActivity, Goto
    from imap_robots import load
    from sensor_msgs.msg import JointState

    robot = load("gripper3")
    j = int(robot.arm_idx[0])
    amax, vmax = float(robot.amax[j]), float(robot.vmax[j])
    name = robot.names[j]
    samples, lock = [], threading.Lock()

    def keep(m):
        k = list(m.name).index(name)
        with lock:
            samples.append((_stamp(m), m.position[k], m.velocity[k]))
    # the simulated clock at 1/5 of the wall clock: the 2.5 rad motion lasts ~6 s (the stamps are simulated time)
    with Graph(_qarm_graph(tmp_path), "--timeout", str(UP_WAIT), "-p", "qarm.time_scale:=0.2", timeout=UP_WAIT):
        with client.lock:   # every sample qarm sends (its poster keeps the last; a deep reader queue)
            sub = client.node.create_subscription(JointState, "/qarm/state", keep, QoSProfile(
                depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST))
        try:
            start = client.latest(JointState, "/qarm/state", timeout=60)
            k = list(start.name).index(name)
            q0 = start.position[k]
            target = q0 + 2.5 if q0 < 0 else q0 - 2.5
            assert robot.lower[j] < target < robot.upper[j]
            goto = client.call_async(Goto, "/qarm/goto", target=JointState(name=[name], position=[target]))
            deadline = time.monotonic() + 60
            while True:   # cruising at the speed limit
                with lock:
                    if samples and abs(samples[-1][2]) > 0.99 * vmax:
                        break
                assert time.monotonic() < deadline and not goto.done(), "the arm never reached its speed limit"
                time.sleep(0.002)
            act = client.latest(GenomState, "/qarm/genom_state", timeout=30, where=lambda m: any(
                a.request == "goto" for a in m.activities))
            aid = next(a.id for a in act.activities if a.request == "goto")
            with lock:
                n_before = len(samples)
            abort = client.call(AbortActivity, "/qarm/abort_activity", timeout=30, id=aid)
            assert abort.success, (abort.exception, abort.detail)
            rep = client.wait(goto, 30)
            assert not rep.success and rep.exception == "genom::interrupted", (rep.exception, rep.detail)
            deadline = time.monotonic() + 30
            while True:   # at rest: a sample with zero speed after the abort
                with lock:
                    if any(abs(v) == 0.0 for _, _, v in samples[n_before:]):
                        break
                assert time.monotonic() < deadline, "the arm did not come to rest"
                time.sleep(0.01)
            time.sleep(0.2)   # noqa: a few samples at rest (not a timing assertion)
        finally:
            with client.lock:
                client.node.destroy_subscription(sub)
    with lock:
        t, q, v = (np.array(x) for x in zip(*samples[max(n_before - 1, 0):]))
    order = np.argsort(t, kind="stable")
    t, q, v = t[order], q[order], v[order]
    keep_ = np.concatenate([[True], np.diff(t) > 0])
    t, q, v = t[keep_], q[keep_], v[keep_]
    direction = np.sign(target - q0)
    rest = int(np.argmax(v == 0.0))
    assert np.all(direction * v >= -TOL), "the joint reversed while braking"
    assert np.all(np.abs(v) <= vmax * (1 + 1e-3)), "faster than the speed limit"
    dv = np.abs(np.diff(v)) / np.diff(t)
    assert dv.max() <= amax * (1 + 1e-3) + TOL, f"braked at {dv.max():.4g} rad/s^2 > a_max {amax:.4g}"
    q_end = q[-1]
    assert np.allclose(q[rest:], q_end, atol=TOL) and np.all(v[rest:] == 0.0), "moved again after coming to rest"
    brake = np.abs(v[:rest]) < np.abs(v[0]) * (1 - 1e-9)   # samples once braking began (v[0] cruising)
    assert brake.any(), "no sample while braking"
    braking = v[:rest][brake] ** 2 / (2 * amax)
    remaining = direction * (q_end - q[:rest][brake])
    assert np.all(remaining >= -TOL), "overshoot: past the stopping point and back"
    assert np.all(remaining <= braking * (1 + 1e-3) + 1e-4), \
        f"beyond the braking distance by {np.max(remaining - braking):.4g} rad"
    assert direction * (target - q_end) > 0.1, "the goto was not stopped short of its target"
    assert np.isclose(q_end, rep.final.position[list(rep.final.name).index(name)], atol=1e-3)
