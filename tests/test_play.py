"""`imap bag play`: a recorded run published again, at its recorded pace, posters latched."""
import os
import signal
import subprocess
import time

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from imap_cli.baginfo import summary
from imap_interfaces.msg import ImapState

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BAG = os.path.join(ROOT, "bags", "pick_and_place.mcap")


def play(*args):
    return subprocess.Popen(["imap", "bag", "play", BAG, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def test_play_publishes_every_message_at_the_recorded_pace_and_latches_posters(client):
    recorded = {t: n for t, _, n, _ in summary(BAG)["topics"]}
    duration, rate = summary(BAG)["duration"], 8.0
    states, arrivals = [], []
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    with client.lock:
        sub = client.node.create_subscription(
            JointState, "/qarm/state", lambda m: (states.append(m), arrivals.append(time.monotonic())), qos)
    proc = play("--rate", str(rate), "--topics", "/qarm/state", "/imap/state", "--hold", "--delay", "1.0")
    try:
        deadline = time.monotonic() + 30
        while (not states or time.monotonic() - arrivals[-1] < 1.0) and time.monotonic() < deadline:
            time.sleep(0.05)                                  # until the states stop coming
        # every one is published (the count below); a loaded subscriber may miss some at 670 Hz
        assert len(states) > 0.5 * recorded["/qarm/state"], (len(states), recorded["/qarm/state"])
        stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in states]
        assert stamps == sorted(stamps)                       # in the recorded order
        # the robot moved in that run, and the pace is the recorded one divided by the rate
        assert len({tuple(m.position) for m in states}) > 100
        span = arrivals[-1] - arrivals[0]
        assert 0.7 * duration / rate < span < 2.0 * duration / rate + 1.0, (span, duration / rate)
        # a late subscriber gets the supervisor's last state: the task done
        last = client.latest(ImapState, "/imap/state", where=lambda m: True)
        assert last.state == "done", last
    finally:
        with client.lock:
            client.node.destroy_subscription(sub)
        proc.send_signal(signal.SIGINT)
        try:
            out = proc.communicate(timeout=10)[0]
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    assert proc.returncode == 0 and f"{recorded['/qarm/state'] + recorded['/imap/state']} messages played" in out, out


def test_play_refuses_what_it_cannot_play(tmp_path):
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"not an mcap file")
    for args, says in (([str(tmp_path / "none.mcap")], "No such file"), ([str(broken)], "imap bag play"),
                       ([BAG, "--topics", "/nowhere"], "no topic /nowhere"), ([BAG, "--rate", "0"], "--rate")):
        res = subprocess.run(["imap", "bag", "play", *args], capture_output=True, text=True, timeout=30)
        assert res.returncode == 2 and says in res.stderr and "Traceback" not in res.stderr, (args, res.stderr)
    res = subprocess.run(["imap", "bag", "info", str(broken)], capture_output=True, text=True, timeout=30)
    assert res.returncode == 2 and "invalid magic" in res.stderr and "Traceback" not in res.stderr, res.stderr
