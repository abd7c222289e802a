"""DDS bound to loopback (issue 14): with env.sh's Fast DDS profile (tools/fastdds_localhost.xml),
no socket of a running graph's processes is bound to another address than 127.0.0.1."""
import ipaddress
import os
import re
import subprocess

import pytest

from helpers import Graph
from imap_interfaces.srv import SetValue

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILE = os.path.join(ROOT, "tools", "fastdds_localhost.xml")


def descendants(pid: int) -> set[int]:
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        out.add(p)
        try:
            with open(f"/proc/{p}/task/{p}/children") as f:
                todo += [int(c) for c in f.read().split()]
        except OSError:
            pass
    return out


def sockets(pids: set[int]) -> list[tuple[str, str, int]]:
    """(protocol, local address, pid) of every UDP and TCP socket of `pids` (ss -uanp, -tanp)."""
    found = []
    for proto, flag in (("udp", "-uanpH"), ("tcp", "-tanpH")):
        for line in subprocess.run(["ss", flag], capture_output=True, text=True, check=True).stdout.splitlines():
            fields = line.split()
            for pid in map(int, re.findall(r"pid=(\d+),", line)):
                if pid in pids:
                    found.append((proto, fields[3].rsplit(":", 1)[0].strip("[]"), pid))
    return found


def loopback(address: str) -> bool:
    try:
        return ipaddress.ip_address(address.split("%")[0]).is_loopback   # 0.0.0.0 and * are not
    except ValueError:
        return False


@pytest.mark.skipif(os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") != PROFILE,
                    reason="another Fast DDS profile was set before env.sh (a robot network)")
def test_no_socket_of_a_running_graph_is_bound_off_loopback(client):
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    with Graph(os.path.join(ROOT, "graphs", "demo.yaml")) as graph:
        assert client.call(SetValue, "/demo/set_value", value=1.5).success   # it talks
        pids = descendants(graph.proc.pid) | {os.getpid()}
        found = sockets(pids)
        assert {pid for _, _, pid in found} - {os.getpid(), graph.proc.pid}, "no module socket seen"
        off = [s for s in found if not loopback(s[1])]
        assert not off, f"sockets off loopback: {off}"
