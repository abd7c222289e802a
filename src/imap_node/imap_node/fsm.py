"""The IMAP controller's machines as tables of stages (thesis 2.3, Fig. 2.3; Table 2.1).

A row (stages.Row): state, the operator it calls (Table 2.1, an execution module, or `choose`), its
request, and the next state on the operator's flag (the reply's `success`) true or false; each row
also builds its request from the task's data and takes what it needs from the reply. `done` ends
the task with success; `!name` ends it with that exception; `failed` with the task's first failure.
"""
from __future__ import annotations

from .hand_over import HAND_OVER, HUMAN, rows
from .pick_and_place import PICK_AND_PLACE
from .stages import failure_name

MACHINES = {"pick_and_place": PICK_AND_PLACE, "hand_over": HAND_OVER, "hand_over_human": rows("qarm", HUMAN)}
FIGURES = {"pick_and_place": "thesis Fig. 2.3", "hand_over": "thesis Fig. 2.6; robot 1 qarm gives, robot 2 qarm2 takes",
           "hand_over_human": "thesis Fig. 2.6, 3.7.1; robot 1 qarm gives, the human takes (/human/take)"}
NOTES = {"pick_and_place": (
    "start at 'placements' (or 'grasps' given a target pose). A module lost or late, or an abort: 'halt'",
    "('halt_held' holding the object). 'failed': the first failure, and where the object is."),
    "hand_over": (
    "start at 'double_grasp'. No double grasp or exchange: 'fallback' into pick-and-place's rows ('placements'",
    "onwards) onto the support nearest the receiver. A module lost or late, or an abort: 'halt' / 'halt_held' stop",
    "both robots. 'failed': the first failure, and who holds the object."),
    "hand_over_human": (
    "start at 'double_grasp' (IGP_op with human_hand). The robot holds the object at the exchange until the human",
    "takes it (/human/receive ends after /human/take); a failure or abort: 'halt' / 'halt_held' stop the robot.")}


def _false(r) -> str:
    name = failure_name(r)
    return f"{r.on_false} ({name})" if name and not r.on_false.startswith("!") else r.on_false


def render(name: str) -> str:
    rows = MACHINES[name]
    cols = [(r.state, r.operator, r.request, r.on_true, _false(r)) for r in rows]
    head = ("state", "operator", "request", "flag true", "flag false")
    w = [max(len(c[i]) for c in cols + [head]) for i in range(4)]
    line = "  ".join(f"{{:<{n}}}" for n in w) + "  {}"
    lines = [f"{name} ({FIGURES[name]})", line.format(*head), "-" * (sum(w) + 8 + len(head[4]))]
    return "\n".join(lines + [line.format(*c) for c in cols] + [""] + list(NOTES[name]))
