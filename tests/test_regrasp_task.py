"""The pick-and-place that must regrasp (issue 12, thesis 2.1.7) across every module: `imap demo` on
scenes/regrasp.yaml, the box lying on its narrow side to stand in the cubby; checked from its bag."""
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
pytestmark = pytest.mark.timeout(1500)   # the demo (its own 1200 s timeout) on a loaded machine
STANDING = (0.92, -0.35, 0.82, 0.0, 0.0, math.pi / 2)   # scenes/regrasp.yaml: in the cubby


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("regrasp")
    bag, summary = str(out / "run.mcap"), str(out / "summary.json")
    done = subprocess.run(["imap", "demo", "--scene", "scenes/regrasp.yaml", "--object", "box", "--seed", "0",
                           "--pose", *map(str, STANDING), "--bag", bag, "--json", summary,
                           "--log", str(out / "demo.log"), "--timeout", "900"],
                          cwd=ROOT, capture_output=True, text=True, timeout=1200)
    return done, bag, json.load(open(summary)) if os.path.exists(summary) else None


def _events(bag):
    from imap_interfaces.srv import Attach, Detach, Regrasp
    return bag_events(bag, {"/objmod/attach": Attach, "/objmod/detach": Detach, "/gp/regrasp": Regrasp})


def test_the_box_is_put_down_once_regrasped_and_stands_in_the_cubby(run):
    done, bag, summary = run
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert summary["success"] and summary["ok"]
    states = [c["state"] for c in summary["calls"]]
    assert "regrasp" in states and states.count("rg_attach") == 1 and "regrasp: step 1 of 2" in done.stdout
    events, objects = _events(bag)
    replies = [r for _, r in events["/gp/regrasp"] if r is not None]
    assert len(replies) == 1 and replies[0].success and len(replies[0].steps) == 2   # one intermediate placement
    for service in ("/objmod/attach", "/objmod/detach"):
        ok = [r for _, r in events[service] if r is not None and r.success]
        assert len(ok) == 2, (service, events[service])
    box = next(o for o in objects.objects if o.id == "box")
    assert not box.attached
    goal = replies[0].steps[-1].placement
    assert np.linalg.norm(pose_matrix(box.pose)[:3, 3] - pose_matrix(goal)[:3, 3]) <= 0.01
    assert quaternion_angle(quaternion(box.pose), quaternion(goal)) <= math.radians(5)
    middle = pose_matrix(replies[0].steps[0].placement)[:3, 3]   # the intermediate placement: not the goal
    assert np.linalg.norm(middle - pose_matrix(goal)[:3, 3]) > 0.05
