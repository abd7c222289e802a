"""DDS bound to loopback (issue 14): with env.sh's Fast DDS profile (tools/fastdds_localhost.xml),
no socket of a running graph's processes is bound to another address than 127.0.0.1: the whole
IMAP graph (graphs/imap.yaml), every module's own sockets seen by `ss -uanp` once it answered."""
import ipaddress
import os
import re
import subprocess

import pytest

from helpers import Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILE = os.path.join(ROOT, "tools", "fastdds_localhost.xml")


def descendants(pid: int) -> set[int]:
    """`pid` and every process under it."""
    import psutil

    try:
        return {pid} | {c.pid for c in psutil.Process(pid).children(recursive=True)}
    except psutil.NoSuchProcess:
        return {pid}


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


@pytest.mark.timeout(600)
@pytest.mark.skipif(os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") != PROFILE,
                    reason="another Fast DDS profile was set before env.sh (a robot network)")
def test_no_socket_of_a_running_graph_is_bound_off_loopback(client):
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    from imap_interfaces.msg import Objects
    from imap_interfaces.srv import AbortActivity

    with Graph(os.path.join(ROOT, "graphs", "imap.yaml"), "--timeout", "300", timeout=300) as graph:
        ready = next(x for x in graph.lines if "ready" in x)
        modules = {n: int(p) for n, p in re.findall(r"/(\w+) \(pid (\d+)\)", ready)}
        assert set(modules) == {"qarm", "xarm", "fingm", "gp", "objmod", "camera", "imap"}, modules
        for name in modules:   # each one talks (a request and its reply)
            rep = client.call(AbortActivity, f"/{name}/abort_activity", timeout=120, id=0)
            assert not rep.success and rep.exception, (name, rep)
        client.latest(Objects, "/objmod/objects", timeout=60)
        found = sockets(descendants(graph.proc.pid) | {os.getpid()})
        seen = {pid for _, _, pid in found}
        silent = [n for n, p in modules.items() if not descendants(p) & seen]
        assert not silent, f"modules without a socket seen: {silent}: {found}"
        off = [s for s in found if not loopback(s[1])]
        assert not off, f"sockets off loopback: {off}"
