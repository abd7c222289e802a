"""The upright YCB mug of scenes/kitchen.yaml with the Barrett hand (issue 12): the gripper can take it
by no sequence of grasps and placements (test_regrasp_approach), the Barrett hand takes it by its wall
from above and lets it go; `imap demo` across every module, checked from its bag."""
from __future__ import annotations

import json
import math
import os
import subprocess

import numpy as np
import pytest

from genom.convert import pose_matrix, quaternion
from helpers import bag_events
from imap_core.poses import quaternion_angle

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
pytestmark = pytest.mark.timeout(1200)   # the demo (its own 900 s timeout) on a loaded machine


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("mug_barrett")
    bag, summary = str(out / "run.mcap"), str(out / "summary.json")
    done = subprocess.run(["imap", "demo", "--object", "mug", "--end-effector", "barrett", "--seed", "0",
                           "--bag", bag, "--json", summary, "--log", str(out / "demo.log"), "--timeout", "900"],
                          cwd=ROOT, capture_output=True, text=True, timeout=1200)
    return done, bag, json.load(open(summary)) if os.path.exists(summary) else None


def _bag(bag):
    """The successful /imap/pick_and_place, /objmod/attach and /objmod/detach replies, the last
    /objmod/objects."""
    from imap_interfaces.srv import Attach, Detach, PickAndPlace
    events, objects = bag_events(bag, {"/imap/pick_and_place": PickAndPlace, "/objmod/attach": Attach,
                                       "/objmod/detach": Detach})
    return {k: [r for _, r in v if r is not None and r.success] for k, v in events.items()}, objects


def test_the_barrett_hand_puts_the_mug_on_the_kitchen_table(run):
    done, bag, summary = run
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert summary["success"] and summary["ok"]
    states = [c["state"] for c in summary["calls"]]
    assert "regrasp" not in states and states[-1] == "leave"     # taken once, let go, and the hand away
    replies, objects = _bag(bag)
    assert len(replies["/objmod/attach"]) == 1 and len(replies["/objmod/detach"]) == 1
    (task,) = replies["/imap/pick_and_place"]
    mug = next(o for o in objects.objects if o.id == "mug")
    assert not mug.attached
    target = pose_matrix(task.target_pose)
    assert np.linalg.norm(pose_matrix(mug.pose)[:3, 3] - target[:3, 3]) <= 0.01
    assert quaternion_angle(quaternion(mug.pose), quaternion(task.target_pose)) <= math.radians(5)
    assert abs(target[1, 3] - 2.0) < 0.4 and abs(target[0, 3]) < 0.4          # on the kitchen table
