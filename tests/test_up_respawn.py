"""`imap up` supervises its graph (issue 14): a module killed with SIGKILL is restarted, the others
keep running, and qarm comes back where the robot was (its state file in the run directory)."""
import os
import re
import signal
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState

from helpers import Graph
from imap_cli.up import load_graph
from imap_interfaces.msg import GenomState
from imap_interfaces.srv import Goto
from genom import convert

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pids(graph) -> dict[str, int]:
    """The modules' process ids, as `imap up` printed them (ready, then each restart)."""
    out = {}
    for line in graph.lines:
        out.update({n: int(p) for n, p in re.findall(r"/(\w+) \(pid (\d+)", line)})
    return out


def wait_for(what, timeout=90.0):
    deadline = time.monotonic() + timeout
    while not what():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


def test_graph_options_fill_respawn_defaults_per_module(tmp_path):
    path = tmp_path / "g.yaml"
    path.write_text("respawn_delay: 0.5\nmodules:\n"
                    "  a: {package: p, executable: e, component: 'm:c'}\n"
                    "  b: {package: p, executable: e, component: 'm:c', respawn: false}\n")
    mods = load_graph(str(path))
    assert (mods["a"]["respawn"], mods["a"]["respawn_delay"], mods["a"]["respawn_limit"]) == (True, 0.5, 5)
    assert mods["b"]["respawn"] is False and mods["b"]["respawn_delay"] == 0.5
    path.write_text("modules:\n  a: {package: p, executable: e, component: 'm:c', respawn_limit: -1}\n")
    with pytest.raises(ValueError):
        load_graph(str(path))


def test_a_killed_qarm_is_restarted_where_the_robot_was_and_the_graph_runs_on(client):
    with Graph(os.path.join(ROOT, "graphs", "robot.yaml"), "-p", "qarm.time_scale:=5.0", "--timeout", "180",
               timeout=200) as graph:   # three modules starting on a loaded machine
        target = [0.4, 0.2, -1.5, 0.3, -0.9, 0.2]
        reply = client.call(Goto, "/qarm/goto", timeout=60,
                            target=JointState(name=[f"j{i}" for i in range(1, 7)], position=target))
        assert reply.success, reply.detail
        reply = client.call(Goto, "/qarm/goto", timeout=60,
                            target=JointState(name=["base_x", "base_y", "base_theta"], position=[0.3, 0.1, 0.2]))
        assert reply.success, reply.detail
        last = np.array(client.latest(JointState, "/qarm/state").position)
        before = pids(graph)
        killed = time.time()
        os.kill(before["qarm"], signal.SIGKILL)
        wait_for(lambda: pids(graph).get("qarm", before["qarm"]) != before["qarm"])
        state = client.latest(JointState, "/qarm/state", timeout=60,
                              where=lambda m: convert.seconds(m.header.stamp) > killed)
        np.testing.assert_allclose(state.position, last, atol=1e-6)   # no teleport
        life = client.latest(GenomState, "/qarm/genom_state", timeout=60,   # the new process says it is one
                             where=lambda m: convert.seconds(m.started) > killed)
        assert convert.seconds(life.started) <= convert.seconds(life.stamp)
        reply = client.call(Goto, "/qarm/goto", timeout=60,
                            target=JointState(name=["j1"], position=[0.0]))
        assert reply.success, reply.detail                              # it answers again
        assert reply.final.position[3] == pytest.approx(0.0) and reply.final.position[0] == pytest.approx(0.3)
        after = pids(graph)
        assert after["xarm"] == before["xarm"] and after["fingm"] == before["fingm"]
        for name in ("xarm", "fingm"):
            os.kill(after[name], 0)                                   # still running
        assert graph.proc.poll() is None
        assert any("restarted /qarm" in line for line in graph.lines), "".join(graph.lines)


def test_the_modules_of_a_killed_imap_up_exit_with_it():
    """`imap up` killed with SIGKILL (as a test's timeout kills `imap demo`, which started it): its
    modules get SIGTERM from the kernel (die_with_parent) and exit; none is left in the domain."""
    with Graph(os.path.join(ROOT, "graphs", "gp.yaml"), "--timeout", "300", timeout=300.0) as graph:
        gp = pids(graph)["gp"]
        graph.proc.send_signal(signal.SIGKILL)      # only imap up itself: its group is not swept
        graph.proc.wait()

        def gone():
            try:
                with open(f"/proc/{gp}/stat") as f:
                    return f.read().split(")")[-1].split()[0] == "Z"
            except FileNotFoundError:
                return True
        wait_for(gone, timeout=60.0)
