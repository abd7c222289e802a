"""`imap list`: the modules in the graph, their requests (control / execution) and posters;
`imap list --gen MODULE`: a module's declaration as GenoM `.gen` text (no graph needed)."""
from __future__ import annotations

import glob
import importlib
import os
import sys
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


def component_spec(module: str, graphs: list[str]) -> str | None:
    """'pkg.mod:attr' of instance `module` in the first graph file that names it."""
    from .up import load_graph

    if ":" in module:
        return module
    for path in graphs:
        spec = load_graph(path).get(module)
        if spec:
            return spec["component"]
    return None


def print_gen(module: str, graph: str | None) -> int:
    from genom import render_gen

    graphs = [graph] if graph else sorted(glob.glob(os.path.join(os.environ.get("IMAP_ROOT", "."),
                                                                 "graphs", "*.yaml")))
    spec = component_spec(module, graphs)
    if spec is None:
        print(f"no module {module!r} in {', '.join(graphs) or 'no graph file'}", file=sys.stderr)
        return 2
    mod_name, attr = spec.split(":")
    print(render_gen(getattr(importlib.import_module(mod_name), attr)))
    return 0


def run(args) -> int:
    if getattr(args, "gen", None):
        return print_gen(args.gen, args.graph)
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
