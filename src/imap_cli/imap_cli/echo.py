"""`imap echo TOPIC [--follow]`: print a poster's last value (latched), or every value."""
from __future__ import annotations

import sys

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from genom.msgconv import import_type, to_yaml

from .graph import GraphError, cli_node, spin_until, topic_publishers


def run(args) -> int:
    node = cli_node("echo")
    try:
        type_name, infos = topic_publishers(node, args.topic, args.discovery)
        msg_type = import_type(type_name)
        latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                         else DurabilityPolicy.VOLATILE)
        count = {"n": 0}

        def show(msg):
            count["n"] += 1
            print(to_yaml(msg) + "---", flush=True)

        node.create_subscription(msg_type, args.topic, show, qos)
        wanted = None if args.follow else (args.count or 1)
        if not spin_until(node, lambda: wanted is not None and count["n"] >= wanted, args.timeout):
            if wanted is not None:
                raise GraphError(f"nothing received on {args.topic} in {args.timeout:g} s")
    except GraphError as e:
        print(f"imap echo: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
    return 0
