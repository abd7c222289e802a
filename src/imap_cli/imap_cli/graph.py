"""Looking things up in the live ROS graph, polling faster than rclpy's wait_for_service."""
from __future__ import annotations

import os
import time

import rclpy
from rclpy.node import Node

POLL = 0.02  # s between graph look-ups (discovery usually takes ~0.06 s, sometimes 2-3 s)
PARAM_SERVICES = ("describe_parameters", "get_parameter_types", "get_parameters",
                  "get_type_description", "list_parameters", "set_parameters",
                  "set_parameters_atomically")


class GraphError(RuntimeError):
    pass


def cli_node(kind: str) -> Node:
    if not rclpy.ok():
        rclpy.init()
    return Node(f"imap_{kind}_{os.getpid()}", start_parameter_services=False)


def spin_until(node: Node, done, timeout: float | None) -> bool:
    """Spin `node` until `done()` is true; False on timeout."""
    deadline = None if timeout is None else time.monotonic() + timeout
    while not done():
        if deadline is not None and time.monotonic() > deadline:
            return False
        rclpy.spin_once(node, timeout_sec=POLL)
    return True


def service_type(node: Node, name: str, timeout: float) -> str:
    """The type ('pkg/srv/T') of a service in the graph, waiting up to `timeout` for it to appear."""
    found = {}

    def look():
        for srv, types in node.get_service_names_and_types():
            if srv == name and types:
                found["type"] = types[0]
        return bool(found)

    if not spin_until(node, look, timeout):
        raise GraphError(f"service {name} not found in the graph after {timeout:g} s")
    return found["type"]


def topic_publishers(node: Node, name: str, timeout: float):
    """(type, [publisher endpoint info]) of a topic, waiting up to `timeout` for a publisher."""
    found = {}

    def look():
        infos = node.get_publishers_info_by_topic(name)
        if infos:
            found["infos"] = infos
        return bool(infos)

    if not spin_until(node, look, timeout):
        raise GraphError(f"no publisher on {name} after {timeout:g} s")
    return found["infos"][0].topic_type, found["infos"]


def modules(node: Node) -> dict[str, dict]:
    """Every node with a genom_state poster: {'/name': {'requests': {...}, 'posters': {...}}}."""
    out = {}
    for name, ns in node.get_node_names_and_namespaces():
        full = (ns.rstrip("/") + "/" + name) if ns != "/" else "/" + name
        try:
            pubs = node.get_publisher_names_and_types_by_node(name, ns)
            srvs = node.get_service_names_and_types_by_node(name, ns)
        except Exception:  # the node left meanwhile
            continue
        if not any(t.endswith("/genom_state") for t, _ in pubs):
            continue
        out[full] = {
            "requests": {s: ts[0] for s, ts in srvs if s.rsplit("/", 1)[-1] not in PARAM_SERVICES},
            "posters": {t: ts[0] for t, ts in pubs if not t.startswith(("/rosout", "/parameter_events"))},
        }
    return out
