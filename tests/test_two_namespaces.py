"""Beyond one machine (issue 14): gP in one network namespace, the supervisor, ObjMod and the robot
(qarm, xarm, fingm) in another, joined only by a veth pair on a private /30 made here. DDS itself
carries the graph across: each side's Fast DDS profile (written here) has a UDPv4 transport on its
veth address only (and shared memory, for the posters between the modules of one side) and the
other side as an initial peer. A pick-and-place asked inside the robot's namespace completes, gP's
operators answering across the veth (its byte counters say the traffic went through it). Skipped where namespaces cannot be made (not root,
no `ip netns`); namespaces, links and processes are removed whatever happens."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys

import pytest
import yaml

from helpers import Graph

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOMAIN = int(os.environ.get("ROS_DOMAIN_ID", "34")) % 100 + 110   # its own domain (the namespaces are private anyway)
TAG = f"imap{os.getpid() % 100000}"
NS = {"planner": f"{TAG}p", "robot": f"{TAG}r"}
ADDR = {"planner": "10.254.34.1", "robot": "10.254.34.2"}   # one /30
UP_WAIT = 300.0
pytestmark = pytest.mark.timeout(900)

PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>veth</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>{own}</address></interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="veth" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports><transport_id>shm</transport_id><transport_id>veth</transport_id></userTransports>
        <builtin>
          <metatrafficUnicastLocatorList><locator><udpv4><address>{own}</address></udpv4></locator></metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>{own}</address></udpv4></locator>
            <locator><udpv4><address>{peer}</address></udpv4></locator>
          </initialPeersList>
        </builtin>
        <defaultUnicastLocatorList><locator><udpv4><address>{own}</address></udpv4></locator></defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
"""


def _why_not() -> str | None:
    if not sys.platform.startswith("linux"):
        return "network namespaces are Linux's"
    if os.geteuid() != 0:
        return f"network namespaces need root (uid {os.geteuid()}); CI runs this as root"
    if shutil.which("ip") is None:
        return "no `ip` command (iproute2)"
    probe = f"{TAG}x"
    made = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if made.returncode:
        return f"`ip netns add` failed: {made.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


def _ip(*args, ns=None):
    cmd = (["ip", "netns", "exec", ns] if ns else []) + ["ip", *args]
    subprocess.run(cmd, check=True, capture_output=True, text=True)


class Namespaces:
    """The two namespaces and the veth pair between them; removed on exit."""

    def __enter__(self):
        try:
            for side, ns in NS.items():
                subprocess.run(["ip", "netns", "add", ns], check=True, capture_output=True)
                _ip("link", "set", "lo", "up", ns=ns)
            _ip("link", "add", f"{TAG}a", "type", "veth", "peer", "name", f"{TAG}b")
            for side, dev in (("planner", f"{TAG}a"), ("robot", f"{TAG}b")):
                _ip("link", "set", dev, "netns", NS[side])
                _ip("addr", "add", f"{ADDR[side]}/30", "dev", dev, ns=NS[side])
                _ip("link", "set", dev, "up", ns=NS[side])
        except BaseException:
            self.__exit__()
            raise
        return self

    def __exit__(self, *exc):
        for ns in NS.values():   # deleting a namespace deletes its end of the veth, and so the pair
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


class Side(Graph):
    """`imap up` of a graph inside a namespace, with that side's profile; its process group killed at the end."""

    def __init__(self, side: str, graph: str, profile: str):
        self.side, self.profile = side, profile
        super().__init__(graph, "--timeout", str(UP_WAIT), timeout=UP_WAIT, prefix=("ip", "netns", "exec", NS[side]),
                         env=self.environment(), grace=15.0)

    def environment(self):
        env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), FASTRTPS_DEFAULT_PROFILES_FILE=self.profile,
                   FASTDDS_DEFAULT_PROFILES_FILE=self.profile, ROS_AUTOMATIC_DISCOVERY_RANGE="SYSTEM_DEFAULT")
        env.pop("ROS_STATIC_PEERS", None)
        return env

    def run(self, *cmd, **kw):
        return subprocess.run(["ip", "netns", "exec", NS[self.side], *cmd], env=self.env, **kw)


def _veth_bytes(side: str) -> int:
    """Bytes the side's end of the veth sent (its kernel counter)."""
    dev = f"{TAG}a" if side == "planner" else f"{TAG}b"
    out = subprocess.run(["ip", "netns", "exec", NS[side], "cat", f"/sys/class/net/{dev}/statistics/tx_bytes"],
                         capture_output=True, text=True, check=True).stdout
    return int(out)


def _graphs(tmp_path):
    with open(os.path.join(ROOT, "graphs", "imap.yaml")) as f:
        mods = yaml.safe_load(f)["modules"]
    for m in mods.values():
        if "scene" in (m.get("parameters") or {}):
            m["parameters"]["scene"] = os.path.join(ROOT, m["parameters"]["scene"])
    mods["qarm"].setdefault("parameters", {})["time_scale"] = 4.0
    out = {}
    for side, names in (("planner", ["gp"]), ("robot", [n for n in mods if n != "gp"])):
        path = tmp_path / f"{side}.yaml"
        path.write_text(yaml.safe_dump({"modules": {n: mods[n] for n in names}}))
        profile = tmp_path / f"{side}.xml"
        peer = ADDR["robot" if side == "planner" else "planner"]
        profile.write_text(PROFILE.format(own=ADDR[side], peer=peer))
        out[side] = (str(path), str(profile))
    return out


WHY_NOT = _why_not()


@pytest.mark.skipif(WHY_NOT is not None, reason=f"two network namespaces cannot be made here: {WHY_NOT}")
def test_a_pick_and_place_completes_with_gp_in_another_network_namespace(tmp_path):
    graphs = _graphs(tmp_path)
    with Namespaces():
        with Side("planner", *graphs["planner"]) as planner, Side("robot", *graphs["robot"]) as robot:
            request = ("{object_id: soup_can, support_id: kitchen_table, seed: 1, target: {position: "
                       "{x: 0.0, y: 1.75, z: 0.72}, orientation: {w: 1.0}}}")
            done = robot.run("imap", "call", "/imap/pick_and_place", request, "--timeout", "400",
                             "--discovery", "60", capture_output=True, text=True, timeout=500)
            out = done.stdout + done.stderr
            assert done.returncode == 0, out + "".join(planner.lines[-20:] + robot.lines[-20:])
            assert "success: true" in out
            assert "/gp/" in out   # gP's operators were called
            sent = _veth_bytes("planner")
            assert sent > 100_000, f"{sent} bytes through the veth from gP's side"   # by DDS over the veth
    left = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
    assert not any(ns in left for ns in NS.values()), left
