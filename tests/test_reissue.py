"""`imap bag reissue`: every committed run re-issued to a fresh gP answers the same; a gP started
with another friction default changes exactly the replies that depend on it; a bag of an older
interface is refused request by request with a clear message; the comparison's tolerances."""
import json
import os
import subprocess

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from geometry_msgs.msg import Point, Pose, Quaternion
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from imap_cli.compare import differences
from imap_interfaces.srv import PlanGrasp, PlanPath

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BAGS = ("pick_and_place", "regrasp", "hand_over", "hand_over_human")


def reissue(bag, *args, timeout=900):
    proc = subprocess.run(["imap", "bag", "reissue", bag, *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)
    return proc.returncode, proc.stdout + proc.stderr


@pytest.mark.parametrize("name", BAGS)
def test_a_committed_run_reissued_to_the_current_tree_answers_the_same(name, tmp_path):
    report = tmp_path / "report.json"
    code, out = reissue(os.path.join(ROOT, "bags", f"{name}.mcap"), "--report", str(report))
    assert code == 0, out
    rows = json.loads(report.read_text())["requests"]
    assert rows and all(r["status"] == "same" for r in rows), out
    assert any(r["service"] == "/gp/plan_path" for r in rows)          # paths too (OMPL, seeded)


def test_another_friction_default_changes_exactly_the_grasp_replies(tmp_path):
    """gP started with mu = 0.8 (its `friction` parameter; the recorded requests give none): the grasp
    set's qualities change; the placements, the compatibility check (a recorded grasp) and the paths
    (recorded goals) do not. The re-issue exits non-zero."""
    report = tmp_path / "report.json"
    code, out = reissue(os.path.join(ROOT, "bags", "pick_and_place.mcap"), "-p", "gp.friction:=0.8",
                        "--report", str(report))
    assert code == 1, out
    rows = json.loads(report.read_text())["requests"]
    changed = {r["service"] for r in rows if r["status"] != "same"}
    assert changed == {"/gp/plan_grasp_set"}, out
    grasps = next(r for r in rows if r["service"] == "/gp/plan_grasp_set")
    assert grasps["status"] == "changed" and any("quality" in d for d in grasps["differences"])
    # `imap view --diff`: the changed reply's grasps beside the recorded ones, one colour each side
    from test_view import read_rrd, timed
    rrd = tmp_path / "diff.rrd"
    view = subprocess.run(["imap", "view", os.path.join(ROOT, "bags", "pick_and_place.mcap"), "--rrd", str(rrd),
                           "--diff", str(report)], capture_output=True, text=True, timeout=300)
    assert view.returncode == 0 and "1 changed replies" in view.stdout, view.stdout + view.stderr
    shown = read_rrd(rrd)
    root = "/world/diff/002_plan_grasp_set"
    sides = [timed(shown[f"{root}/{side}/grasps/contacts", False], "Points3D:positions")[1][0]
             for side in ("recorded", "reissued")]
    assert len(sides[0]) == len(sides[1]) > 0 and sides[0] != sides[1]           # other grasps
    assert shown[f"{root}/differences", False]


def _older_interface(src, dst, service_type="imap_interfaces/srv/PlanPath_Event"):
    """A copy of the bag `src` in which `service_type` was recorded with another definition (a field
    its request had then and has no more), as a bag of an older interface version is."""
    with open(src, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        writer = Writer(out)
        writer.start(profile="ros2", library="test")
        schemas = {}
        for sid, s in summary.schemas.items():
            data = s.data + b"\nfloat64 retired_field\n" if s.name == service_type else s.data
            schemas[sid] = writer.register_schema(s.name, s.encoding, data)
        channels = {cid: writer.register_channel(c.topic, c.message_encoding, schemas[c.schema_id], c.metadata)
                    for cid, c in summary.channels.items()}
        for _, channel, m in reader.iter_messages(log_time_order=True):
            writer.add_message(channels[channel.id], m.log_time, m.data, m.publish_time, m.sequence)
        writer.finish()


def test_a_bag_of_an_older_interface_is_refused_request_by_request(tmp_path):
    old = tmp_path / "old.mcap"
    _older_interface(os.path.join(ROOT, "bags", "pick_and_place.mcap"), old)
    report = tmp_path / "report.json"
    code, out = reissue(str(old), "--report", str(report))
    assert code == 1 and "Traceback" not in out, out
    rows = json.loads(report.read_text())["requests"]
    refused = [r for r in rows if r["service"] == "/gp/plan_path"]
    assert refused and all(r["status"] == "not comparable" for r in refused)
    assert "another definition of imap_interfaces/srv/PlanPath" in refused[0]["differences"][0]
    assert all(r["status"] == "same" for r in rows if r["service"] != "/gp/plan_path")   # the others checked


def test_a_file_that_is_not_a_bag_is_refused(tmp_path):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not a bag")
    code, out = reissue(str(bad), timeout=60)
    assert code == 2 and "not a readable MCAP file" in out and "Traceback" not in out


def _pose(x, angle_deg=0.0):
    import math
    h = math.radians(angle_deg) / 2
    return Pose(position=Point(x=x), orientation=Quaternion(z=math.sin(h), w=math.cos(h)))


def test_the_comparison_is_field_aware():
    a = PlanGrasp.Response(success=True, detail="20 grasps in 0.05 s")
    a.grasp.grasp_frame, a.grasp.quality, a.counts.generated = _pose(0.1), 0.05, 2808
    b = PlanGrasp.Response(success=True, detail="20 grasps in 0.09 s")          # another time only
    b.grasp.grasp_frame, b.grasp.quality, b.counts.generated = _pose(0.1009, 0.4), 0.05 * (1 + 1e-7), 2808
    a.counts.seconds_total, b.counts.seconds_total = 0.1, 0.3
    assert differences(a, b) == []
    b.grasp.grasp_frame = _pose(0.1011, 0.4)                                       # 1.1 mm
    assert [d.split(":")[0] for d in differences(a, b)] == ["grasp.grasp_frame.position"]
    b.grasp.grasp_frame, b.grasp.quality = _pose(0.1, 0.6), 0.0501                 # 0.6 deg, 2e-3 rel.
    assert {d.split(":")[0] for d in differences(a, b)} == {"grasp.grasp_frame.orientation", "grasp.quality"}
    b.grasp.grasp_frame, b.grasp.quality, b.counts.generated, b.detail = _pose(0.1), 0.05, 2807, "19 grasps in 0.09 s"
    assert differences(a, b) == ["counts.generated: 2808 -> 2807"]                # counts exact, detail's numbers not


def test_paths_compare_by_their_ends_and_length():
    def path(*states):
        return PlanPath.Response(success=True, path=JointTrajectory(
            joint_names=["j1", "j2"], points=[JointTrajectoryPoint(positions=list(s)) for s in states]))
    a = path((0, 0), (1, 0), (1, 1))
    assert differences(a, path((0, 0), (0.5, 0), (1, 0), (1, 1))) == []            # other waypoints, same length
    assert differences(a, path((0, 0), (1, 1))) != []                              # shorter by 29%
    assert "end" in differences(a, path((0, 0), (1, 0), (1, 1.01)))[0]
    assert differences(a, path()) == ["path: 3 -> 0 points"]
    assert differences(path(), path()) == []
