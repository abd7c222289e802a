"""`imap record FILE.mcap [--duration S] [--topics T ...]`: record the graph's topics (every
poster, and every request/reply on the `<service>/_service_event` topics of service
introspection) until Ctrl-C or the duration, in the rosbag2 MCAP layout (see bagfile.py).

Topics are discovered while recording; each is subscribed with the QoS its publishers offer
(as rosbag2 does: reliable / transient local when all of them are), so latched posters give
their last value, with a deep queue. Payloads are the CDR bytes as received (raw subscriptions).
On Ctrl-C (SIGINT) or SIGTERM the recorder drains its subscriptions until they are quiet, then
closes the bag; messages its publishers sent but it never got (gaps in the DDS sequence numbers)
are counted in the bag's metadata (`custom_data: imap.dropped_messages`, read by `imap bag info`).
"""
from __future__ import annotations

import signal
import sys
import time

import rclpy
import rclpy.executors
import yaml
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from genom.msgconv import import_type

from .bagfile import BagWriter, qos_yaml
from .graph import cli_node

IGNORED = ("/rosout", "/parameter_events")
DISCOVERY_PERIOD = 0.5  # s between looks for new topics
DEPTH = 1000            # messages a subscription queues while the recorder writes
QUIET = 0.5             # s without a message sent before the stop: the subscriptions are drained
DRAIN_MAX = 10.0        # s at most of draining after the stop (a graph that goes on publishing)


def subscription_qos(infos) -> QoSProfile:
    reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _type_hash(info) -> str:
    h = getattr(info, "topic_type_hash", "")
    return h if isinstance(h, str) else str(h or "")


class Gaps:
    """Messages a topic's publisher sent that the recorder never got: gaps in the publication
    sequence numbers DDS gives each message (one writer per topic; a lower number is a new writer,
    e.g. a restarted module). Topics with several publishers are not counted."""

    def __init__(self):
        self.last: dict[str, int] = {}
        self.counted: set[str] = set()
        self.dropped: dict[str, int] = {}

    def see(self, topic: str, seq: int) -> None:
        if topic not in self.counted or not seq:
            return
        last = self.last.get(topic)
        if last is not None and seq > last + 1:
            self.dropped[topic] = self.dropped.get(topic, 0) + seq - last - 1
        self.last[topic] = seq


class Recorder:
    def __init__(self, node, bag: BagWriter, wanted):
        self.node, self.bag, self.wanted = node, bag, wanted
        self.gaps = Gaps()
        self.last_message = time.monotonic()
        self.stopped_ns = 0   # wall-clock ns of the stop (0: recording)

    def discover(self) -> list[str]:
        """Subscribe to the topics not recorded yet; the new ones."""
        node, bag, new = self.node, self.bag, []
        for name, types in node.get_topic_names_and_types():
            if name in bag.topics or name.startswith(IGNORED) or (self.wanted and name not in self.wanted):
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
            if len(infos) == 1:
                self.gaps.counted.add(name)
            node.create_subscription(msg_type, name, lambda data, info, n=name: self.on_message(n, data, info),
                                     subscription_qos(infos), raw=True)
            new.append(name)
        return new

    def on_message(self, topic: str, data: bytes, info) -> None:
        now = time.time_ns()
        sent = int(info.get("source_timestamp") or 0)
        if not self.stopped_ns or sent <= self.stopped_ns:   # periodic posters sent after the stop
            self.last_message = time.monotonic()             # do not keep the drain going
        self.gaps.see(topic, int(info.get("publication_sequence_number") or 0))
        self.bag.write(topic, data, now, sent or None)

    def drain(self, executor) -> None:
        """After the stop: take messages until none sent before the stop came for QUIET s (at
        most DRAIN_MAX s)."""
        self.stopped_ns = time.time_ns()
        end = time.monotonic() + DRAIN_MAX
        self.last_message = time.monotonic()
        while time.monotonic() < end and time.monotonic() - self.last_message < QUIET:
            executor.spin_once(timeout_sec=0.01)


def run(args) -> int:
    stop = {"now": False}
    if not rclpy.ok():   # no rclpy signal handler: on Ctrl-C the context must live to drain
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.update(now=True))
    node = cli_node("record")
    bag = BagWriter(args.file)
    rec = Recorder(node, bag, set(args.topics or []))
    end = None if args.duration is None else time.monotonic() + args.duration
    print(f"imap record: recording to {args.file} (Ctrl-C to stop)", flush=True)
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    try:
        next_look = 0.0
        while not stop["now"] and (end is None or time.monotonic() < end):
            if time.monotonic() >= next_look:
                for name in rec.discover():
                    print(f"imap record: + {name} [{bag.topics[name]['type']}]", flush=True)
                next_look = time.monotonic() + DISCOVERY_PERIOD
            executor.spin_once(timeout_sec=0.05)
        rec.drain(executor)   # what is on its way when asked to stop
    finally:
        dropped = rec.gaps.dropped
        bag.custom_data["imap.dropped_messages"] = yaml.safe_dump(dropped, default_flow_style=True).strip()
        bag.close()
        node.destroy_node()
        rclpy.try_shutdown()
    counts = sum(t["count"] for t in bag.topics.values())
    print(f"imap record: {counts} messages on {len(bag.topics)} topics in {args.file}", flush=True)
    if dropped:
        print(f"imap record: dropped {sum(dropped.values())} messages: {dropped}", file=sys.stderr)
    return 0
