"""`imap bag play FILE.mcap [--rate R] [--topics T ...] [--delay S] [--hold]`: publish a recorded
run again, as `ros2 bag play` does: every message of the chosen topics at its recorded time
(relative to the first, divided by the rate), as the CDR bytes recorded, each topic with the QoS
its recorded publishers offered (reliable / transient local when all of them were, so a replayed
poster is latched again). `--hold` keeps the publishers, and so the posters' last values, until
Ctrl-C once the bag has been played.
"""
from __future__ import annotations

import signal
import sys
import time

import rclpy
import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from genom.msgconv import import_type

from .graph import cli_node


def publisher_qos(offered: str) -> QoSProfile:
    """The QoS to replay a topic with, from its `offered_qos_profiles` (rosbag2's YAML)."""
    profiles = yaml.safe_load(offered or "[]") or []
    reliable = all(p.get("reliability") == int(ReliabilityPolicy.RELIABLE) for p in profiles)
    latched = bool(profiles) and all(p.get("durability") == int(DurabilityPolicy.TRANSIENT_LOCAL) for p in profiles)
    depth = max([int(p.get("depth", 0)) for p in profiles] + [1 if latched else 100])
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def channels(path: str, wanted) -> dict:
    """{channel id: (topic, type name, QoS)} of the bag's topics (those wanted, if given)."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    if summary is None:
        raise ValueError(f"{path}: no MCAP summary (an unfinished recording?)")
    out = {}
    for cid, c in summary.channels.items():
        if wanted and c.topic not in wanted:
            continue
        schema = summary.schemas.get(c.schema_id)
        if schema is None or c.message_encoding != "cdr":
            continue
        out[cid] = (c.topic, schema.name, publisher_qos(c.metadata.get("offered_qos_profiles", "")))
    missing = set(wanted or ()) - {t for t, _, _ in out.values()}
    if missing:
        raise ValueError(f"{path}: no topic {', '.join(sorted(missing))}")
    return out


ACKED = 10.0   # s the player waits, after the last message, for reliable subscribers to have them all


def run(args) -> int:
    if args.rate <= 0:
        print("imap bag play: --rate must be positive", file=sys.stderr)
        return 2
    try:
        topics = channels(args.file, set(args.topics or []))
    except (OSError, ValueError, McapError) as e:
        print(f"imap bag play: {e}", file=sys.stderr)
        return 2
    stop = {"now": False}
    signal.signal(signal.SIGTERM, lambda *_: stop.update(now=True))
    node = cli_node("play")
    publishers, skipped = {}, set()
    for cid, (topic, type_name, qos) in topics.items():
        try:
            publishers[cid] = node.create_publisher(import_type(type_name), topic, qos)
        except (ImportError, AttributeError, ValueError):
            skipped.add(type_name)
    for type_name in sorted(skipped):
        print(f"imap bag play: skipping {type_name}: not installed", file=sys.stderr)
    print(f"imap bag play: {args.file}: {len(publishers)} topics at rate {args.rate:g}", flush=True)
    count = 0
    try:
        time.sleep(args.delay)    # subscribers discover the publishers first
        with open(args.file, "rb") as f:
            first, t0 = None, time.monotonic()
            chosen = sorted({topic for topic, _, _ in topics.values()})
            for _, channel, message in make_reader(f).iter_messages(topics=chosen, log_time_order=True):
                if stop["now"]:
                    break
                pub = publishers.get(channel.id)
                if pub is None:
                    continue
                first = message.log_time if first is None else first
                wait = t0 + (message.log_time - first) * 1e-9 / args.rate - time.monotonic()
                if wait > 0:
                    time.sleep(wait)
                pub.publish(message.data)
                count += 1
        late = [p.topic_name for p in publishers.values() if not p.wait_for_all_acked(Duration(seconds=ACKED))]
        if late:      # a reliable subscriber that has not had every message yet (it may be gone)
            print(f"imap bag play: not acknowledged within {ACKED:g} s on {', '.join(sorted(late))}", file=sys.stderr)
        print(f"imap bag play: {count} messages played", flush=True)
        while args.hold and not stop["now"]:
            time.sleep(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
