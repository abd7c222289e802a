"""`imap view BAG --diff REPORT`: the replies a re-issue found changed (imap bag reissue --report),
each beside the recorded one, at the time of its request:

    world/diff/<k>_<request>/recorded    the recorded reply's grasps and path (RECORDED, blue)
    world/diff/<k>_<request>/reissued    the new reply's (REISSUED, orange)
    world/diff/<k>_<request>/differences the fields that differ (text)
"""
from __future__ import annotations

import json

import numpy as np
import rerun as rr

from genom.msgconv import from_yaml, import_type

from ..reissue import recorded
from . import grasps

RECORDED, REISSUED = (60, 120, 240), (250, 140, 30)


def log(converter, bag: str, report_path: str) -> int:
    """Log the changed replies of the report on `converter`'s recording; how many."""
    with open(report_path) as f:
        report = json.load(f)
    calls = recorded(bag, report["modules"]).calls
    shown = 0
    for row in report["requests"]:
        if not row.get("reply") or row["index"] > len(calls):
            continue
        call = calls[row["index"] - 1]
        new = from_yaml(import_type(call.srv).Response, row["reply"])
        converter.rec.set_time("bag_time", timestamp=np.datetime64(call.time, "ns"))
        root = f"world/diff/{row['index']:03d}_{call.service.rsplit('/', 1)[-1]}"
        for side, reply, colour in (("recorded", call.reply, RECORDED), ("reissued", new, REISSUED)):
            grasps.log(converter.rec, f"{root}/{side}/grasps", grasps.of_reply(reply), converter.mu, colour)
            if getattr(reply, "path", None) is not None and reply.path.points:
                converter.path(reply.path, f"{root}/{side}/path", (colour, colour))
        converter.rec.log(f"{root}/differences", rr.TextDocument(
            f"{call.service}: {row['status']}\n" + "\n".join(row["differences"])))
        shown += 1
    return shown
