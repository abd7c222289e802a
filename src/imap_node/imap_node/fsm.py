"""The IMAP controller's state machines as tables (thesis 2.3, Fig. 2.3; Table 2.1).

A row: state, the operator it calls (Table 2.1, or an execution module), the request, and the
next state on the operator's flag (the reply's `success`) true or false. `done` ends the task
with success; a state name starting with `!` ends it with that exception.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Row:
    state: str
    operator: str
    request: str
    on_true: str
    on_false: str


PICK_AND_PLACE = (
    Row("placements", "SP_op", "/gp/stable_placements", "grasps", "!imap::no_placement"),
    Row("grasps", "SG_op", "/gp/plan_grasp_set (OD_op: on its parts if none whole)", "compatibility",
        "!imap::no_grasp"),
    Row("compatibility", "CT_op", "/gp/check_compatibility", "transit", "next_grasp"),
    Row("next_grasp", "choose", "(next ranked grasp)", "compatibility", "!imap::needs_regrasp"),
    Row("transit", "PP_op", "/gp/plan_path", "approach", "next_grasp"),
    Row("approach", "xarm", "/xarm/track_path", "close", "!imap::execution_failed"),
    Row("close", "fingm", "/fingm/close", "attach", "!imap::grasp_failed"),
    Row("attach", "ObjMod", "/objmod/attach", "transfer", "!imap::world_model"),
    Row("transfer", "PP_op", "/gp/plan_path", "carry", "!imap::no_path"),
    Row("carry", "xarm", "/xarm/track_path", "open", "!imap::execution_failed"),
    Row("open", "fingm", "/fingm/open", "detach", "!imap::execution_failed"),
    Row("detach", "ObjMod", "/objmod/detach", "retreat", "!imap::world_model"),
    Row("retreat", "PP_op", "/gp/plan_path", "leave", "!imap::no_path"),
    Row("leave", "xarm", "/xarm/track_path", "done", "!imap::execution_failed"),
)

MACHINES = {"pick_and_place": PICK_AND_PLACE}


def table(rows) -> dict[str, Row]:
    return {r.state: r for r in rows}


def render(name: str) -> str:
    rows = MACHINES[name]
    w = [max([len(h)] + [len(getattr(r, f)) for r in rows])
         for f, h in (("state", "state"), ("operator", "operator"), ("request", "request"), ("on_true", "flag true"))]
    head = f"{'state':<{w[0]}}  {'operator':<{w[1]}}  {'request':<{w[2]}}  {'flag true':<{w[3]}}  flag false"
    lines = [f"{name} (thesis Fig. 2.3): start at {rows[0].state!r} (or 'grasps' given a target pose)",
             head, "-" * len(head)]
    lines += [f"{r.state:<{w[0]}}  {r.operator:<{w[1]}}  {r.request:<{w[2]}}  {r.on_true:<{w[3]}}  {r.on_false}"
              for r in rows]
    return "\n".join(lines)
