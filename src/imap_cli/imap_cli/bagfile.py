"""An MCAP file in the rosbag2 layout (rosbag2_storage_mcap, ROS 2 Jazzy): profile `ros2`;
one schema per type (name `pkg/msg/Type`, encoding `ros2msg`, the full definition text); one
channel per topic (message encoding `cdr`, metadata `offered_qos_profiles`: the publishers' QoS as
rosbag2 serialises it, and `topic_type_hash`); on close, the `rosbag2` metadata record (the bag's
metadata.yaml as `serialized_metadata`, version 8). `ros2 bag info|play` read it on a full install.
`BagWriter` writes one; `read` gives a bag's messages back, decoded.
"""
from __future__ import annotations

import os
import sys

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from rclpy.serialization import deserialize_message

from genom.msgconv import import_type

from .msgdefs import full_text

METADATA_VERSION = 8   # rosbag2 in Jazzy: QoS policies written as integers
CHUNK = 8 << 20        # bytes: large chunks let zstd find the repeated meshes of /objmod/objects


def _duration(d) -> dict:
    ns = int(d.nanoseconds)
    return {"sec": ns // 10**9, "nsec": ns % 10**9}


def qos_yaml(profiles) -> str:
    """rclpy QoS profiles (of a topic's publishers) as rosbag2's `offered_qos_profiles`."""
    return yaml.safe_dump([{
        "history": int(p.history), "depth": int(p.depth), "reliability": int(p.reliability),
        "durability": int(p.durability), "deadline": _duration(p.deadline),
        "lifespan": _duration(p.lifespan), "liveliness": int(p.liveliness),
        "liveliness_lease_duration": _duration(p.liveliness_lease_duration),
        "avoid_ros_namespace_conventions": bool(p.avoid_ros_namespace_conventions),
    } for p in profiles], sort_keys=False)


class BagWriter:
    def __init__(self, path: str):
        self.path = path
        self._file = open(path, "wb")
        self._mcap = Writer(self._file, compression=CompressionType.ZSTD, chunk_size=CHUNK)
        self._mcap.start(profile="ros2", library="imap record (rosbag2 mcap layout)")
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, dict] = {}   # name -> {channel, type, qos, hash, count}
        self.custom_data: dict[str, str] = {}
        self.start_ns = self.end_ns = None

    def add_topic(self, name: str, type_name: str, qos: str, type_hash: str = "") -> None:
        if name in self.topics:
            return
        if type_name not in self._schemas:
            self._schemas[type_name] = self._mcap.register_schema(
                name=type_name, encoding="ros2msg", data=full_text(type_name).encode())
        channel = self._mcap.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schemas[type_name],
            metadata={"offered_qos_profiles": qos, "topic_type_hash": type_hash})
        self.topics[name] = dict(channel=channel, type=type_name, qos=qos, hash=type_hash, count=0)

    def write(self, topic: str, data: bytes, log_ns: int, publish_ns: int | None = None) -> None:
        t = self.topics[topic]
        self._mcap.add_message(channel_id=t["channel"], log_time=log_ns, data=data,
                               publish_time=log_ns if publish_ns is None else publish_ns,
                               sequence=t["count"])
        t["count"] += 1
        self.start_ns = log_ns if self.start_ns is None else min(self.start_ns, log_ns)
        self.end_ns = log_ns if self.end_ns is None else max(self.end_ns, log_ns)

    def metadata(self) -> dict:
        start = self.start_ns or 0
        duration = (self.end_ns or 0) - start
        count = sum(t["count"] for t in self.topics.values())
        name = os.path.basename(self.path)
        return {
            "version": METADATA_VERSION, "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration}, "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [{
                "topic_metadata": {"name": n, "type": t["type"], "serialization_format": "cdr",
                                   "offered_qos_profiles": t["qos"], "type_description_hash": t["hash"]},
                "message_count": t["count"]} for n, t in self.topics.items()],
            "compression_format": "", "compression_mode": "",
            "relative_file_paths": [name],
            "files": [{"path": name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": count}],
            "custom_data": dict(self.custom_data), "ros_distro": os.environ.get("ROS_DISTRO", "jazzy"),
        }

    def close(self) -> None:
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(self.metadata(), sort_keys=False)})
        self._mcap.finish()
        self._file.close()


def read(path: str, topics=None):
    """(topic, log time ns, message) of `topics` (None: all) in log-time order, decoded with
    rclpy (mcap-ros2-support refuses the `_Event` type names of service events); ValueError if
    `path` is not a readable MCAP file. Messages whose recorded definition differs from the
    installed one (a bag of an older version) are skipped, and counted on stderr at the end."""
    same, skipped = {}, {}
    with open(path, "rb") as f:
        try:
            for schema, channel, message in make_reader(f).iter_messages(topics=topics):
                if schema.id not in same:
                    same[schema.id] = installed(schema)
                if not same[schema.id]:
                    skipped[channel.topic] = skipped.get(channel.topic, 0) + 1
                    continue
                yield channel.topic, message.log_time, deserialize_message(message.data, import_type(schema.name))
        except McapError as e:
            raise ValueError(f"{path}: not a readable MCAP file ({type(e).__name__}: {e})") from e
    if skipped:
        print(f"{path}: skipped {sum(skipped.values())} messages recorded with other definitions than the "
              f"installed ones: " + ", ".join(f"{t} ({n})" for t, n in sorted(skipped.items())), file=sys.stderr)


def installed(schema) -> bool:
    """The type is installed with the fields the bag recorded (comments aside)."""
    try:
        return _fields(full_text(schema.name)) == _fields(schema.data.decode())
    except (ImportError, AttributeError, ValueError, OSError):
        return False


def _fields(definition: str) -> list[str]:
    """The definition's lines without comments and blank lines, spaces normalised."""
    lines = (" ".join(line.split("#")[0].split()) for line in definition.splitlines())
    return [line for line in lines if line]
