"""`imap call SERVICE [TYPE] [YAML]`: like `ros2 service call`, type found in the graph."""
from __future__ import annotations

import sys
import time

from genom.msgconv import from_yaml, import_type, to_yaml

from .graph import GraphError, cli_node, service_type, spin_until


def call(service: str, values: str = "", type_name: str | None = None,
         timeout: float | None = None, discovery: float = 10.0):
    """Call `service` with the request built from YAML; returns (response, seconds)."""
    node = cli_node("call")
    try:
        type_name = type_name or service_type(node, service, discovery)
        srv = import_type(type_name)
        request = from_yaml(srv.Request, values)
        client = node.create_client(srv, service)
        if not spin_until(node, client.service_is_ready, discovery):
            raise GraphError(f"service {service} does not answer")
        t0 = time.monotonic()
        future = client.call_async(request)
        if not spin_until(node, future.done, timeout):
            raise GraphError(f"no reply from {service} in {timeout:g} s")
        return future.result(), time.monotonic() - t0
    finally:
        node.destroy_node()


def run(args) -> int:
    type_name, values = args.type, args.values
    if type_name and "/" not in type_name:  # `imap call /s '{...}'`: one positional, the YAML
        type_name, values = None, type_name
    try:
        response, seconds = call(args.service, values or "", type_name, args.timeout, args.discovery)
    except (GraphError, ValueError) as e:
        print(f"imap call: {e}", file=sys.stderr)
        return 2
    print(to_yaml(response), end="")
    print(f"# {seconds * 1000:.1f} ms", file=sys.stderr)
    if getattr(response, "success", True) is False:
        print(f"imap call: {response.exception}: {response.detail}", file=sys.stderr)
        return 1
    return 0
