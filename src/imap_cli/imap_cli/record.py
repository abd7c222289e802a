"""`imap record FILE.mcap [--duration S] [--topics T ...]`: record the graph's topics (every
poster, and every request/reply on the `<service>/_service_event` topics of service
introspection) until Ctrl-C or the duration, in the rosbag2 MCAP layout (see bagfile.py).

Topics are discovered while recording; each is subscribed with the QoS its publishers offer
(as rosbag2 does: reliable / transient local when all of them are), so latched posters give
their last value. Payloads are the CDR bytes as received (raw subscriptions).
"""
from __future__ import annotations

import signal
import sys
import time

import rclpy
import rclpy.executors
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from genom.msgconv import import_type

from .bagfile import BagWriter, qos_yaml
from .graph import cli_node

IGNORED = ("/rosout", "/parameter_events")
DISCOVERY_PERIOD = 0.5  # s between looks for new topics
DRAIN = 0.3             # s of messages still taken after the stop


def subscription_qos(infos) -> QoSProfile:
    reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _type_hash(info) -> str:
    h = getattr(info, "topic_type_hash", "")
    return h if isinstance(h, str) else str(h or "")


def discover(node, bag: BagWriter, wanted) -> list[str]:
    """Subscribe to the topics not recorded yet; the new ones."""
    new = []
    for name, types in node.get_topic_names_and_types():
        if name in bag.topics or name.startswith(IGNORED) or (wanted and name not in wanted):
            continue
        infos = [i for i in node.get_publishers_info_by_topic(name) if i.node_name != node.get_name()]
        if not infos or not types:
            continue
        try:
            msg_type = import_type(types[0])
        except (ImportError, AttributeError, ValueError):
            print(f"imap record: skipping {name}: type {types[0]} is not installed", file=sys.stderr)
            continue
        bag.add_topic(name, types[0], qos_yaml([i.qos_profile for i in infos]), _type_hash(infos[0]))
        node.create_subscription(msg_type, name, lambda data, n=name: bag.write(n, data, time.time_ns()),
                                 subscription_qos(infos), raw=True)
        new.append(name)
    return new


def _drain(executor, seconds: float) -> None:
    """Handle every message that arrives for `seconds` (one spin handles one message)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.005)


def run(args) -> int:
    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    node = cli_node("record")
    bag = BagWriter(args.file)
    wanted = set(args.topics or [])
    end = None if args.duration is None else time.monotonic() + args.duration
    print(f"imap record: recording to {args.file} (Ctrl-C to stop)", flush=True)
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    try:
        next_look = 0.0
        while rclpy.ok() and not stop["now"] and (end is None or time.monotonic() < end):
            if time.monotonic() >= next_look:
                for name in discover(node, bag, wanted):
                    print(f"imap record: + {name} [{bag.topics[name]['type']}]", flush=True)
                next_look = time.monotonic() + DISCOVERY_PERIOD
            _drain(executor, 0.05)
    except KeyboardInterrupt:
        pass
    finally:
        try:
            _drain(executor, DRAIN)   # what is on its way when asked to stop
        except Exception:
            pass
        bag.close()
        node.destroy_node()
        rclpy.try_shutdown()
    counts = sum(t["count"] for t in bag.topics.values())
    print(f"imap record: {counts} messages on {len(bag.topics)} topics in {args.file}", flush=True)
    return 0
