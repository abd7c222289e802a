"""`imap bag info FILE.mcap`: topics, types, message counts, duration (as `ros2 bag info`), and
what the recording may have lost: the messages the recorder counted as dropped (gaps in the DDS
sequence numbers, in the bag's metadata) and requests whose service events are not a pair
(a request received without its reply sent, or a reply without its request)."""
from __future__ import annotations

import sys

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader

from . import bagfile

REQUEST_RECEIVED, RESPONSE_SENT = 1, 2   # service_msgs/ServiceEventInfo, as a server introspects


def summary(path: str) -> dict:
    """{'duration': s, 'start': s, 'messages': n, 'topics': [(topic, type, count, qos)],
    'dropped': {topic: n}}."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        s = reader.get_summary()
        if s is None or s.statistics is None:
            raise ValueError(f"{path}: no MCAP summary (an unfinished recording?)")
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    st = s.statistics
    topics = sorted((c.topic, s.schemas[c.schema_id].name if c.schema_id in s.schemas else "?",
                     st.channel_message_counts.get(cid, 0), c.metadata.get("offered_qos_profiles", ""))
                    for cid, c in s.channels.items())
    custom = (yaml.safe_load(meta.get("rosbag2", {}).get("serialized_metadata", "")) or {}).get("custom_data") or {}
    return {"duration": (st.message_end_time - st.message_start_time) * 1e-9,
            "start": st.message_start_time * 1e-9, "messages": st.message_count, "topics": topics,
            "dropped": yaml.safe_load(custom.get("imap.dropped_messages", "{}")) or {}}


def unpaired_requests(path: str) -> dict[str, dict[str, int]]:
    """Per service (its event topic), how many requests were received without a reply in the bag
    ('unanswered') and replies sent without their request ('no_request')."""
    events = [t for t, *_ in summary(path)["topics"] if t.endswith("/_service_event")]
    seen: dict[str, dict[tuple, set]] = {t: {} for t in events}
    for topic, _, ev in bagfile.read(path, topics=events):
        key = (bytes(ev.info.client_gid), ev.info.sequence_number)
        seen[topic].setdefault(key, set()).add(ev.info.event_type)
    out = {}
    for topic, calls in seen.items():
        unanswered = sum(REQUEST_RECEIVED in k and RESPONSE_SENT not in k for k in calls.values())
        orphans = sum(RESPONSE_SENT in k and REQUEST_RECEIVED not in k for k in calls.values())
        if unanswered or orphans:
            out[topic] = {"unanswered": unanswered, "no_request": orphans}
    return out


def run(args) -> int:
    try:
        info = summary(args.file)
        unpaired = unpaired_requests(args.file)
    except (OSError, ValueError, McapError) as e:
        print(f"imap bag info: {e}", file=sys.stderr)
        return 2
    print(f"Files:       {args.file}")
    print("Storage id:  mcap")
    print(f"Duration:    {info['duration']:.3f}s")
    print(f"Messages:    {info['messages']}")
    print(f"Topics:      {len(info['topics'])}")
    width = max((len(t[0]) for t in info["topics"]), default=0)
    for topic, type_name, count, _ in info["topics"]:
        print(f"  {topic:<{width}}  {type_name}  {count}")
    dropped = info["dropped"]
    print(f"Dropped:     {sum(dropped.values())}" + "".join(f"\n    {t}  {n}" for t, n in sorted(dropped.items())))
    print(f"Unpaired requests: {sum(sum(v.values()) for v in unpaired.values())}" +
          "".join(f"\n    {t}  unanswered {v['unanswered']}, reply without request {v['no_request']}"
                  for t, v in sorted(unpaired.items())))
    return 0
