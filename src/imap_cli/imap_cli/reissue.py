"""`imap bag reissue BAG [--modules gp,objmod] [--graph GRAPH] [-p MODULE.PARAM:=VALUE] [--attach]
[--report OUT.json]`: a recorded run as a regression test.

The chosen modules are started alone from the graph file (`imap up`, no respawn; or, --attach, the
live ones are used), and every request the run made to them is sent again in recorded order (their
abort and kill requests aside), each after the posters recorded before it were published again: the
world the run started from (ObjMod's first /objmod/poses and /objmod/meshes, the robot's first
/qarm/state) and then as it changed, so that each module reads the inputs it read then. ObjMod,
when it is chosen, starts from the run's first /objmod/objects (a scene file of it: world_scene). Only the
last value of each poster before a request is published (reliable, latched, as the modules' inputs
are), and the request is sent once the modules have acknowledged them. Posters of the chosen modules
themselves are not published (they write them). Each new reply is compared with the recorded one
field by field (compare.py) and a table prints, per request: same, changed (which fields, by how
much), newly failing, newly succeeding, no reply, or not comparable (recorded with another
definition of its type than the installed one: an older interface). Exit 0 only if every reply is
the same; 1 otherwise; 2 if the bag or the graph cannot be used. The report (--report, JSON) holds
each row and the new replies that are not the same (YAML): `imap view BAG --diff REPORT` shows them
beside the recorded ones.

The planners are random but seeded by the request (gP) and OMPL's generators are seeded once per
process, so a fresh module answering the same requests in the same order gives the same replies.
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field

import rclpy
import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from genom.msgconv import import_type, to_yaml

from .bagfile import installed
from .compare import differences
from .graph import cli_node, spin_until
from .running import Running
from .up import DEFAULT_GRAPH, load_graph, override

EVENT = "/_service_event"
CONTROL = ("abort_activity", "kill")           # requests about execution, not answers: not re-issued
IGNORED = ("/rosout", "/parameter_events")
REQUEST_RECEIVED, RESPONSE_SENT = 1, 2       # service_msgs/ServiceEventInfo
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
ACKED = 10.0          # s at most for the modules to acknowledge the posters before a request
DISCOVERY = 30.0      # s at most for a module's service to appear


@dataclass
class Call:
    service: str            # e.g. /gp/plan_path
    srv: str                # e.g. imap_interfaces/srv/PlanPath
    time: int               # ns: when the module received the request (its event's source time)
    request: object = None  # None: recorded with another definition (not comparable)
    reply: object = None


@dataclass
class Run:
    """What a bag recorded of the chosen modules: their calls in order, and every other poster as
    (publication time ns, topic, type name, CDR bytes), in publication order: the recorder logs a
    latched poster when it gets it, which may be after a request that the module served with it."""
    calls: list = field(default_factory=list)
    posters: list = field(default_factory=list)
    skipped_posters: dict = field(default_factory=dict)    # topic -> type: another definition
    world: object = None                                   # the first /objmod/objects: where it started


def _module(topic: str) -> str:
    return topic.split("/")[1] if topic.count("/") >= 2 else ""


def recorded(path: str, modules) -> Run:
    """The calls to `modules` and the other posters of the bag at `path` (ValueError if unreadable)."""
    run, pending, same = Run(), {}, {}
    try:
        with open(path, "rb") as f:
            for schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
                topic = channel.topic
                if schema.id not in same:
                    same[schema.id] = installed(schema)
                if topic.endswith(EVENT):
                    service = topic[:-len(EVENT)]
                    if _module(service) not in modules or service.rsplit("/", 1)[-1] in CONTROL:
                        continue
                    srv = schema.name.removesuffix("_Event")
                    if not same[schema.id]:
                        if not any(c.service == service and c.request is None for c in run.calls):
                            run.calls.append(Call(service, srv, message.publish_time))
                        continue
                    event = deserialize_message(message.data, import_type(schema.name))
                    key = (bytes(event.info.client_gid), event.info.sequence_number)
                    if event.info.event_type == REQUEST_RECEIVED and event.request:
                        pending[key] = Call(service, srv, message.publish_time, event.request[0])
                        run.calls.append(pending[key])
                    elif event.info.event_type == RESPONSE_SENT and event.response and key in pending:
                        pending.pop(key).reply = event.response[0]
                elif topic == "/objmod/objects" and run.world is None and same[schema.id]:
                    run.world = deserialize_message(message.data, import_type(schema.name))
                    if "objmod" not in modules:
                        run.posters.append((message.publish_time, topic, schema.name, message.data))
                elif _module(topic) not in modules and not topic.startswith(IGNORED):
                    if same[schema.id]:
                        run.posters.append((message.publish_time, topic, schema.name, message.data))
                    else:
                        run.skipped_posters[topic] = schema.name
    except (OSError, McapError) as e:
        raise ValueError(f"{path}: not a readable MCAP file ({type(e).__name__}: {e})") from e
    run.posters.sort(key=lambda p: p[0])
    run.calls.sort(key=lambda c: c.time)
    return run


def world_scene(objects, directory: str) -> str:
    """A scene file (objmod_node.scene_file) of a recorded world (an Objects poster): each object and
    piece of furniture with its mesh (a PLY file), pose, density and flags, so that ObjMod starts
    where the run started. Other robots' and the human's bodies (ids with a ':') are left to their
    own modules."""
    import trimesh
    from scipy.spatial.transform import Rotation

    from genom import convert

    scene = {"fixed": [], "objects": []}
    for m in objects.objects:
        if ":" in m.id or m.attached:
            continue
        mesh = trimesh.Trimesh(*convert.mesh_of(m), process=False)
        path = os.path.join(directory, f"{m.id}.ply")
        mesh.export(path)
        pose = convert.pose_matrix(m.pose)
        volume = abs(float(mesh.volume))
        entry = {"id": m.id, "source": path, "xyz": pose[:3, 3].tolist(),
                 "rpy": Rotation.from_matrix(pose[:3, :3]).as_euler("xyz").tolist()}
        if m.mass > 0 and volume > 0:
            entry["density"] = m.mass / volume
        if m.fixed:
            scene["fixed"].append(dict(entry, support=bool(m.support)))
        else:
            scene["objects"].append(entry)
    path = os.path.join(directory, "world.yaml")
    with open(path, "w") as out:
        yaml.safe_dump(scene, out, sort_keys=False)
    return path


class Modules:
    """The chosen modules of a graph file started alone (`imap up`, no respawn) for the re-issue."""

    def __init__(self, graph: str, modules, params=(), timeout: float = 120.0):
        mods = load_graph(graph)
        missing = [m for m in modules if m not in mods]
        if missing:
            raise ValueError(f"{graph}: no module {', '.join(missing)} (it has {', '.join(mods)})")
        mods = {m: dict(mods[m], respawn=False) for m in modules}
        override(mods, list(params))
        self.file = tempfile.NamedTemporaryFile("w", suffix=".yaml", prefix="imap-reissue-", delete=False)
        yaml.safe_dump({"modules": mods}, self.file)
        self.file.close()
        self.up = Running(["imap", "up", self.file.name, "--timeout", str(timeout)], timeout, grace=15.0)
        try:
            self.up.start()
        except RuntimeError:
            os.unlink(self.file.name)
            raise

    def stop(self) -> None:
        self.up.close()
        os.unlink(self.file.name)


def verdict(call: Call, reply) -> tuple[str, list[str]]:
    """(status, differences) of a new reply against the recorded one."""
    if call.request is None:
        return "not comparable", [f"recorded with another definition of {call.srv} than the installed one "
                                  f"(an older interface): not re-issued"]
    if reply is None:
        return "no reply", []
    if call.reply is None:
        return "no recorded reply", []
    was, now = getattr(call.reply, "success", True), getattr(reply, "success", True)
    diffs = differences(call.reply, reply)
    if was and not now:
        return "newly failing", [f"{reply.exception}: {reply.detail}"]
    if now and not was:
        return "newly succeeding", [f"was {call.reply.exception}: {call.reply.detail}"]
    return ("same" if not diffs else "changed"), diffs


def reissue(run: Run, node, timeout: float, live: set = frozenset(), out=sys.stdout) -> list[dict]:
    """Send the run's calls again through `node`, the posters before each published first (but
    those of `live` topics, which a live module writes); the rows of the report."""
    publishers, last, rows = {}, {}, []
    posters = iter(run.posters)
    ahead = next(posters, None)
    clients = {}
    for k, call in enumerate(run.calls):
        due = {}
        while ahead is not None and ahead[0] <= call.time:
            due[ahead[1]] = ahead
            ahead = next(posters, None)
        for topic, (_, _, type_name, data) in due.items():
            if topic in live or last.get(topic) == data:
                continue
            if topic not in publishers:
                publishers[topic] = node.create_publisher(import_type(type_name), topic, LATCHED)
            publishers[topic].publish(data)
            last[topic] = data
        for pub in publishers.values():
            pub.wait_for_all_acked(Duration(seconds=ACKED))
        reply, seconds = None, 0.0
        if call.request is not None:
            if call.service not in clients:
                clients[call.service] = node.create_client(import_type(call.srv), call.service)
            client = clients[call.service]
            if spin_until(node, client.service_is_ready, DISCOVERY):
                t0 = time.monotonic()
                future = client.call_async(call.request)
                if spin_until(node, future.done, timeout):
                    reply, seconds = future.result(), time.monotonic() - t0
        status, diffs = verdict(call, reply)
        rows.append({"index": k + 1, "service": call.service, "status": status, "differences": diffs,
                     "recorded_success": getattr(call.reply, "success", None),
                     "success": getattr(reply, "success", None), "seconds": round(seconds, 3),
                     "reply": to_yaml(reply) if reply is not None and status != "same" else ""})
        print(f"{k + 1:>3}  {call.service:<32} {status:<17} " + "; ".join(diffs[:3]) +
              (f" (+{len(diffs) - 3} more)" if len(diffs) > 3 else ""), file=out, flush=True)
    return rows


def run(args) -> int:
    modules = [m.strip().strip("/") for m in args.modules.split(",") if m.strip()]
    try:
        recording = recorded(args.file, modules)
    except ValueError as e:
        print(f"imap bag reissue: {e}", file=sys.stderr)
        return 2
    if not recording.calls:
        print(f"imap bag reissue: {args.file} holds no request to {', '.join(modules)}", file=sys.stderr)
        return 2
    for topic, type_name in sorted(recording.skipped_posters.items()):
        print(f"imap bag reissue: {topic} not published again: recorded with another definition of "
              f"{type_name} than the installed one", file=sys.stderr)
    graph, params = None, list(args.param or ())
    workdir = tempfile.mkdtemp(prefix="imap-reissue-")
    try:
        if "objmod" in modules and recording.world is not None and not any(p.startswith("objmod.scene:=")
                                                                           for p in params):
            params.append(f"objmod.scene:={world_scene(recording.world, workdir)}")
        if not args.attach:
            graph = Modules(args.graph or DEFAULT_GRAPH, modules, params, args.timeout)
    except (OSError, ValueError, RuntimeError) as e:
        print(f"imap bag reissue: {e}", file=sys.stderr)
        shutil.rmtree(workdir, ignore_errors=True)
        return 2
    node = cli_node("reissue")
    try:
        live = set()
        if args.attach:     # posters a live module writes are its own, not the bag's
            first = recording.calls[0]
            client = node.create_client(import_type(first.srv), first.service)
            if not spin_until(node, client.service_is_ready, DISCOVERY):
                print(f"imap bag reissue: {first.service} does not answer", file=sys.stderr)
                return 2
            node.destroy_client(client)
            live = {t for _, t, _, _ in recording.posters if node.get_publishers_info_by_topic(t)}
        print(f"imap bag reissue: {args.file}: {len(recording.calls)} requests to {', '.join(modules)}",
              flush=True)
        rows = reissue(recording, node, args.timeout, live)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        if graph is not None:
            graph.stop()
        shutil.rmtree(workdir, ignore_errors=True)
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    print("imap bag reissue: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    if args.report:
        with open(args.report, "w") as f:
            json.dump({"bag": os.path.abspath(args.file), "modules": modules, "params": list(args.param or ()),
                       "requests": rows, "counts": counts}, f, indent=1)
    return 0 if set(counts) == {"same"} else 1
