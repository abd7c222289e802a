"""`imap list`: the modules in the graph, their requests (control / execution) and posters."""
from __future__ import annotations

import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from imap_interfaces.msg import GenomState

from .graph import cli_node, modules, spin_until


def settled_modules(node, wait: float, quiet: float = 1.0) -> dict:
    """Modules in the graph once discovery settles: unchanged for `quiet` s, or after `wait` s."""
    t_end = time.monotonic() + wait
    found, since = {}, time.monotonic()
    while time.monotonic() < t_end:
        rclpy.spin_once(node, timeout_sec=0.05)
        now = modules(node)
        if now != found:
            found, since = now, time.monotonic()
        elif found and time.monotonic() - since > quiet:
            break
    return found


def run(args) -> int:
    node = cli_node("list")
    try:
        found = settled_modules(node, args.wait)
        states = {}
        qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for name in found:
            node.create_subscription(GenomState, f"{name}/genom_state",
                                     lambda m, n=name: states.setdefault(n, m), qos)
        spin_until(node, lambda: len(states) == len(found), 2.0)
        for name in sorted(found):
            info, st = found[name], states.get(name)
            kinds = {}
            if st:
                kinds.update({r: "control" for r in st.control_requests})
                kinds.update({r: "execution" for r in st.execution_requests})
            print(name)
            print("  requests:")
            for srv, typ in sorted(info["requests"].items()):
                kind = kinds.get(srv.rsplit("/", 1)[-1], "")
                print(f"    {srv}  [{typ}]" + (f"  ({kind})" if kind else ""))
            print("  posters:")
            for topic, typ in sorted(info["posters"].items()):
                print(f"    {topic}  [{typ}]")
        if not found:
            print("no modules found")
    finally:
        node.destroy_node()
    return 0
