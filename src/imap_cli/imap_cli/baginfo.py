"""`imap bag info FILE.mcap`: topics, types, message counts, duration (as `ros2 bag info`)."""
from __future__ import annotations

import sys

from mcap.exceptions import McapError
from mcap.reader import make_reader


def summary(path: str) -> dict:
    """{'duration': s, 'start': s, 'messages': n, 'topics': [(topic, type, count, qos)]}."""
    with open(path, "rb") as f:
        s = make_reader(f).get_summary()
    if s is None or s.statistics is None:
        raise ValueError(f"{path}: no MCAP summary (an unfinished recording?)")
    st = s.statistics
    topics = sorted((c.topic, s.schemas[c.schema_id].name if c.schema_id in s.schemas else "?",
                     st.channel_message_counts.get(cid, 0), c.metadata.get("offered_qos_profiles", ""))
                    for cid, c in s.channels.items())
    return {"duration": (st.message_end_time - st.message_start_time) * 1e-9,
            "start": st.message_start_time * 1e-9, "messages": st.message_count, "topics": topics}


def run(args) -> int:
    try:
        info = summary(args.file)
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
    return 0
