"""The regrasping pick-and-place when it cannot or does not finish (issue 12), across processes on
scenes/regrasp.yaml: a goal with no regrasp path ends with gp::no_regrasp and the box where it was;
an abort during the carry to the intermediate placement (after the attach, inside a regrasp step)
ends with the box put down on the table, released, ObjMod, /qarm/state and the reply agreeing."""
from __future__ import annotations

import math
import os

import numpy as np
import pytest

from helpers import Graph
from test_supervisor_faults import UP, UP_WAIT, _states, _wait_for

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pytestmark = pytest.mark.timeout(1200)
TABLE_TOP = 0.72   # scenes/regrasp.yaml


def _pose(xyz, rpy):
    from geometry_msgs.msg import Point, Pose, Quaternion
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_euler("xyz", rpy).as_quat()
    return Pose(position=Point(x=xyz[0], y=xyz[1], z=xyz[2]), orientation=Quaternion(x=x, y=y, z=z, w=w))


STANDING = _pose((0.92, -0.35, 0.82), (0, 0, math.pi / 2))   # in the cubby: one re-placement needed
FLAT = _pose((0.92, -0.35, 0.7455), (0, -math.pi / 2, 0))    # lying flat in it: no grasp reaches it


def _graph(time_scale: float):
    return Graph(os.path.join(ROOT, "graphs", "imap.yaml"), *UP, "-p", "objmod.scene:=scenes/regrasp.yaml",
                 "-p", f"qarm.time_scale:={time_scale}", timeout=UP_WAIT)


def _box(client, **kw):
    from imap_interfaces.msg import Objects

    return next(o for o in client.latest(Objects, "/objmod/objects", timeout=60, where=lambda m: any(
        o.id == "box" for o in m.objects), **kw).objects if o.id == "box")


def _at_rest(client):
    """A /qarm/state equal to the one before it (waited for: qarm publishes every period)."""
    from sensor_msgs.msg import JointState

    last = []

    def still(m):
        q = np.array(m.position)
        same = bool(last) and np.abs(q - last[-1]).max() < 1e-9
        last.append(q)
        return same
    return np.array(client.latest(JointState, "/qarm/state", timeout=60, where=still).position)


def test_a_goal_no_regrasp_path_reaches_ends_with_no_regrasp_and_the_box_where_it_was(client):
    from imap_interfaces.srv import PickAndPlace

    with _graph(4.0):
        before = _box(client).pose
        q0 = _at_rest(client)
        client.client(PickAndPlace, "/imap/pick_and_place", timeout=60)
        reply = client.call(PickAndPlace, "/imap/pick_and_place", timeout=900, object_id="box", target=FLAT, seed=0)
        assert not reply.success and reply.exception == "imap::no_regrasp", (reply.exception, reply.detail)
        rg = [c for c in reply.calls if c.name == "RG_op"]
        assert len(rg) == 1 and not rg[0].flag and rg[0].exception == "gp::no_regrasp", rg
        assert "nodes explored" in rg[0].detail and "gp::no_regrasp" in reply.detail
        assert not any(c.name in ("PP_op", "xarm", "fingm", "ObjMod") for c in reply.calls)   # nothing moved
        box = _box(client)
        assert box.pose == before and not box.attached and reply.final_pose == before
        assert np.abs(_at_rest(client) - q0).max() < 1e-9


def test_an_abort_during_the_carry_to_the_intermediate_placement_puts_the_box_down_released(client):
    from genom.convert import configuration, mesh_arrays, pose_matrix
    from imap_interfaces.msg import GenomState
    from imap_interfaces.srv import AbortActivity, PickAndPlace
    from imap_robots import load
    from sensor_msgs.msg import JointState

    with _graph(0.5):   # slow motions: the carry lasts while the abort is sent
        states, sub = _states(client)
        client.client(PickAndPlace, "/imap/pick_and_place", timeout=60)
        task = client.call_async(PickAndPlace, "/imap/pick_and_place", object_id="box", target=STANDING, seed=0)
        aid = next(a.id for a in client.latest(GenomState, "/imap/genom_state", timeout=60, where=lambda m: any(
            a.request == "pick_and_place" for a in m.activities)).activities if a.request == "pick_and_place")
        _wait_for(states, task, "rg_carry", timeout=900)   # the box attached, on its way to the intermediate placement
        # the abort's reply comes when the task ended (GenoM): after the box is put back down
        assert client.call(AbortActivity, "/imap/abort_activity", id=aid, timeout=600).success
        reply = client.wait(task, 600)
        assert not reply.success and reply.exception == "genom::interrupted", (reply.exception, reply.detail)
        called = [c.state for c in reply.calls]
        assert "rg_attach" in called and "rg_open" not in called, called   # inside the regrasp step
        listing = "\n".join(f"{c.state} {c.flag} {c.exception} {c.detail}" for c in reply.calls) + "\n" + reply.detail
        assert "put_back_detach" in called, listing
        down = ["put_back_transfer", "put_back_carry", "put_back_open", "put_back_detach"]
        i = called.index("put_back_detach") + 1
        assert called[i - len(down):i] == down and all(c.flag for c in reply.calls[i - len(down):i]), listing
        assert "box rests on table" in reply.detail and "released" in reply.detail, reply.detail
        robot = load("gripper3")
        _at_rest(client)                                         # qarm: still, the fingers open, the hand away
        q = configuration(robot, client.latest(JointState, "/qarm/state"))
        np.testing.assert_allclose(q[robot.finger_idx], robot.open_fingers(), atol=1e-3)
        box = _box(client)                                       # ObjMod: released where the reply says
        assert not box.attached and box.pose == reply.final_pose
        v, _ = mesh_arrays(box.mesh)
        m = pose_matrix(box.pose)
        assert abs((v @ m[:3, :3].T + m[:3, 3])[:, 2].min() - TABLE_TOP) < 0.01   # resting on the table
        assert np.linalg.norm(robot.frame_pose(q, "tool")[:3, 3] - m[:3, 3]) > 0.05
        with client.lock:
            client.node.destroy_subscription(sub)

