"""Recorded runs: `imap record` writes the rosbag2 MCAP layout; mcap-ros2-support reads it back."""
import os
import signal
import subprocess
import threading
import time

import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import deserialize_message, serialize_message

from genom.msgconv import import_type
from helpers import Graph
from imap_cli import baginfo
from imap_interfaces.srv import SetValue, Wait

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BURST = 200   # requests in a row, then the recorder is stopped at once


def decode(schema, data):
    return DecoderFactory().decoder_for("cdr", schema)(data)


def test_objects_definition_decodes_with_mcap_ros2():
    """The poster with the deepest type (meshes, poses, headers) round-trips through the schema."""
    from mcap.records import Schema

    from imap_cli.msgdefs import full_text
    from imap_interfaces.msg import ObjectModel, Objects
    from genom import convert

    text = full_text("imap_interfaces/msg/Objects")
    assert "\nMSG: imap_interfaces/ObjectModel\n" in text and "\nMSG: shape_msgs/MeshTriangle\n" in text
    msg = Objects(objects=[ObjectModel(id="cube", mass=0.2, mesh=convert.mesh_msg(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]), inertia=[float(i) for i in range(9)])])
    out = decode(Schema(id=1, name="imap_interfaces/msg/Objects", encoding="ros2msg", data=text.encode()),
                 serialize_message(msg))
    assert out.objects[0].id == "cube" and out.objects[0].mesh.triangles[0].vertex_indices == [0, 1, 2]
    assert list(out.objects[0].inertia) == list(range(9))


class Recorder:
    """`imap record FILE` as a process; `seen(topic)` once it subscribed to that topic."""

    def __init__(self, path):
        self.proc = subprocess.Popen(["imap", "record", path], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, start_new_session=True)
        self.lines = []
        threading.Thread(target=lambda: [self.lines.append(line) for line in self.proc.stdout],
                         daemon=True).start()

    def wait_for(self, *topics, timeout=20.0):
        deadline = time.monotonic() + timeout
        while not all(any(f"+ {t} " in line for line in self.lines) for t in topics):
            assert time.monotonic() < deadline, "recorder did not subscribe:\n" + "".join(self.lines)
            time.sleep(0.05)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            return self.proc.wait(timeout=10)
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()


def test_record_a_demo_run_with_posters_requests_replies_and_qos(client, tmp_path):
    path = str(tmp_path / "run.mcap")
    with Graph(os.path.join(ROOT, "graphs", "demo.yaml")):
        rec = Recorder(path)
        try:
            rec.wait_for("/demo/genom_state", "/demo/value", "/demo/wait/_service_event",
                         "/demo/set_value/_service_event")
            assert client.call(Wait, "/demo/wait", duration=0.2).success
            assert client.call(SetValue, "/demo/set_value", value=2.5).success
            for i in range(BURST):   # back to back (the services' queues hold 10 requests)
                assert client.call(SetValue, "/demo/set_value", value=float(i % 100)).success
        finally:   # stopped at once: the recorder drains what is on its way before closing
            assert rec.stop() == 0, "".join(rec.lines)

    with open(path, "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        channels = {c.topic: c for c in summary.channels.values()}
        schemas = summary.schemas
        assert all(s.encoding == "ros2msg" and s.data for s in schemas.values())
        assert all(c.message_encoding == "cdr" for c in channels.values())
        qos = yaml.safe_load(channels["/demo/genom_state"].metadata["offered_qos_profiles"])
        assert (qos[0]["reliability"], qos[0]["durability"]) == (1, 1)   # reliable, transient local
        assert channels["/demo/genom_state"].metadata["topic_type_hash"].startswith("RIHS01_")
        events, values, states = [], [], []
        for schema, channel, message in reader.iter_messages():
            if channel.topic.endswith("/_service_event"):  # mcap-ros2's parser refuses '_' in type
                events.append((channel.topic, deserialize_message(message.data, import_type(schema.name))))
            elif channel.topic == "/demo/value":
                values.append(decode(schema, message.data).data)
            elif channel.topic == "/demo/genom_state":
                states.append(decode(schema, message.data))
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert 2.5 in values and states and all(s.module == "demo" for s in states)
    waits = [e for t, e in events if t == "/demo/wait/_service_event"]
    assert [e.info.event_type for e in waits] == [1, 2]          # REQUEST_RECEIVED, RESPONSE_SENT
    assert waits[0].request[0].duration == 0.2 and waits[1].response[0].success
    sets = [e for t, e in events if t == "/demo/set_value/_service_event"]
    assert sets[1].response[0].value == 2.5
    calls = {}   # every request its pair of events: received, then its reply sent
    for t, e in events:
        calls.setdefault((t, bytes(e.info.client_gid), e.info.sequence_number), []).append(e.info.event_type)
    assert len(calls) == BURST + 2 and all(types == [1, 2] for types in calls.values()), calls
    assert baginfo.unpaired_requests(path) == {}
    bag = yaml.safe_load(meta["rosbag2"]["serialized_metadata"])
    assert bag["version"] == 8 and bag["storage_identifier"] == "mcap"
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in bag["topics_with_message_count"]}
    assert counts["/demo/wait/_service_event"] == 2 and bag["message_count"] == sum(counts.values())
    assert yaml.safe_load(bag["custom_data"]["imap.dropped_messages"]) == {}   # no gap in DDS sequences

    info = subprocess.run(["imap", "bag", "info", path], capture_output=True, text=True, timeout=30)
    assert info.returncode == 0, info.stderr
    lines = {line.split()[0]: line.split()[1:] for line in info.stdout.splitlines() if line.startswith("  /")}
    assert lines["/demo/wait/_service_event"] == ["imap_interfaces/srv/Wait_Event", "2"]
    assert lines["/demo/value"][0] == "std_msgs/msg/Float64" and "Duration:" in info.stdout
    assert "Dropped:     0\n" in info.stdout and "Unpaired requests: 0\n" in info.stdout


def test_bag_info_reports_dropped_messages_and_unpaired_requests(tmp_path):
    """What the recorder counted as lost, and a request whose reply is not in the bag."""
    from rclpy.qos import QoSProfile

    from imap_cli import bagfile

    path = str(tmp_path / "lossy.mcap")
    bag = bagfile.BagWriter(path)
    bag.add_topic("/demo/wait/_service_event", "imap_interfaces/srv/Wait_Event", bagfile.qos_yaml([QoSProfile(depth=10)]))
    for seq, kind in ((1, 1), (1, 2), (2, 1)):          # request 2 received, its reply never recorded
        ev = Wait.Event()
        ev.info.event_type, ev.info.sequence_number = kind, seq
        bag.write("/demo/wait/_service_event", serialize_message(ev), seq * 10**9 + kind)
    bag.custom_data["imap.dropped_messages"] = "{/qarm/state: 3}"
    bag.close()
    assert baginfo.unpaired_requests(path) == {"/demo/wait/_service_event": {"unanswered": 1, "no_request": 0}}
    info = subprocess.run(["imap", "bag", "info", path], capture_output=True, text=True, timeout=30)
    assert "Dropped:     3\n    /qarm/state  3" in info.stdout, info.stdout
    assert "Unpaired requests: 1\n    /demo/wait/_service_event  unanswered 1" in info.stdout


def test_messages_recorded_with_other_definitions_are_skipped_not_misread(tmp_path, capsys):
    """A bag of an older version: messages whose recorded fields differ from the installed type's."""
    from rclpy.qos import QoSProfile

    from imap_cli import bagfile
    from imap_interfaces.msg import ImapState

    path = str(tmp_path / "old.mcap")
    bag = bagfile.BagWriter(path)
    bag._schemas["imap_interfaces/msg/ImapState"] = bag._mcap.register_schema(
        name="imap_interfaces/msg/ImapState", encoding="ros2msg", data=b"string state\nint32 since\n")
    qos = bagfile.qos_yaml([QoSProfile(depth=1)])
    bag.add_topic("/imap/state", "imap_interfaces/msg/ImapState", qos)
    bag.add_topic("/demo/state", "imap_interfaces/msg/ImapState", qos)
    bag.topics["/demo/state"]["channel"] = bag._mcap.register_channel(
        topic="/demo/state", message_encoding="cdr", schema_id=bag._mcap.register_schema(
            name="imap_interfaces/msg/ImapState", encoding="ros2msg",
            data=("# comments may differ\n" + bagfile.full_text("imap_interfaces/msg/ImapState")).encode()))
    for topic in ("/imap/state", "/demo/state"):
        bag.write(topic, serialize_message(ImapState(state="done")), 10**9)
    bag.close()
    read = list(bagfile.read(path))
    assert [(t, m.state) for t, _, m in read] == [("/demo/state", "done")]
    assert "skipped 1 messages" in capsys.readouterr().err
