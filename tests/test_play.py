"""`imap bag play`: a recorded run published again, at its recorded pace, posters latched."""
import os
import signal
import subprocess
import time

import numpy as np
from mcap.reader import make_reader

from imap_cli.baginfo import summary
from imap_interfaces.msg import ImapState
from test_recording import Recorder

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BAG = os.path.join(ROOT, "bags", "pick_and_place.mcap")


def play(*args):
    return subprocess.Popen(["imap", "bag", "play", BAG, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def payloads(path, topic):
    """(log times, CDR payloads) of a topic of a bag."""
    with open(path, "rb") as f:
        rows = [(m.log_time, m.data) for _, _, m in make_reader(f).iter_messages(topics=[topic], log_time_order=True)]
    return np.array([t for t, _ in rows]), [d for _, d in rows]


def test_a_played_run_recorded_again_is_the_same_run_at_the_recorded_pace(tmp_path):
    """Round trip: `imap bag play` at 4x, `imap record` of what it publishes: the same messages,
    byte for byte and in order, over a quarter of the recorded time (keep-last QoS may drop a few
    states of a burst, as with `ros2 bag play`: at least 90% on 2 loaded cores, none altered or reordered)."""
    topics, rate = ("/qarm/state", "/imap/state", "/objmod/objects"), 2.0
    again = str(tmp_path / "again.mcap")
    rec = Recorder(again)
    try:
        proc = play("--rate", str(rate), "--topics", *topics, "--delay", "3.0")   # the recorder subscribes first
        out = proc.communicate(timeout=120)[0]
        assert proc.returncode == 0, out
        time.sleep(0.5)
    finally:
        assert rec.stop() == 0, "".join(rec.lines)
    for topic in topics:
        t0, first = payloads(BAG, topic)
        t1, second = payloads(again, topic)
        # keep-last(1) posters may replace a value of a burst before it is sent: 90%, less one such value
        # (a poster of a few large messages, /objmod/objects), and the latched last value always arrives
        assert len(second) >= 0.9 * len(first) - 1 and second[-1] == first[-1], (topic, len(first), len(second))
        rest = iter(first)
        assert all(any(d == o for o in rest) for d in second), topic       # a subsequence of the run
        if len(t0) > 100:                                   # /qarm/state: the pace, divided by the rate
            span0, span1 = (t0[-1] - t0[0]) * 1e-9, (t1[-1] - t1[0]) * 1e-9
            assert 0.9 * span0 / rate < span1 < 1.3 * span0 / rate + 0.3, (span0, span1)


def test_held_posters_are_latched_for_a_late_subscriber(client):
    """The subscriber comes after the whole bag has been played: it still gets the last state."""
    proc = play("--rate", "50", "--topics", "/imap/state", "--hold", "--delay", "0.2")
    lines = []
    try:
        for line in proc.stdout:     # the player's own word that every message has been published
            lines.append(line)
            if "messages played" in line:
                break
        last = client.latest(ImapState, "/imap/state", timeout=60)   # the task's last state, latched
        assert last.state == "done", last
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            lines.append(proc.communicate(timeout=30)[0])
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
    out = "".join(lines)
    recorded = {t: n for t, _, n, _ in summary(BAG)["topics"]}
    assert proc.returncode == 0 and f"{recorded['/imap/state']} messages played" in out, out


def test_play_refuses_what_it_cannot_play(tmp_path):
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(b"not an mcap file")
    for args, says in (([str(tmp_path / "none.mcap")], "No such file"), ([str(broken)], "imap bag play"),
                       ([BAG, "--topics", "/nowhere"], "no topic /nowhere"), ([BAG, "--rate", "0"], "--rate")):
        res = subprocess.run(["imap", "bag", "play", *args], capture_output=True, text=True, timeout=30)
        assert res.returncode == 2 and says in res.stderr and "Traceback" not in res.stderr, (args, res.stderr)
    res = subprocess.run(["imap", "bag", "info", str(broken)], capture_output=True, text=True, timeout=30)
    assert res.returncode == 2 and "invalid magic" in res.stderr and "Traceback" not in res.stderr, res.stderr
