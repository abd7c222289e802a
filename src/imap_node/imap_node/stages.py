"""The supervisor's stage runner: a machine is a table of stages (thesis 2.3, Fig. 2.3), in the spirit of
MoveIt Task Constructor's stages.

A `Row` names its state, its operator (Table 2.1, an execution module, or `choose`: decided here from
the task's data), the module's client, how its request is built from the task's data (`build`), what a
successful reply gives the later rows (`take`), and the next state on the flag (the reply's `success`)
true or false. `done` ends the task with success; `!name` ends it with that exception; `failed` ends it
with the task's first failure (kept through a recovery branch). `run` executes one period of a machine
(one call of the `step` codel); the rows hold all of the task's behaviour.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, Callable

from genom import ETHER, GenomError, Pause
from imap_interfaces.msg import OperatorCall

TERMINALS = ("done", "failed")


@dataclass(frozen=True)
class Row:
    state: str
    operator: str                 # SP_op, SG_op, CT_op, PP_op, xarm, fingm, ObjMod, qarm, or choose
    request: str                  # the service it calls (shown by `imap fsm` and on /imap/state)
    on_true: str
    on_false: str
    client: str = ""              # the Component's client ("" for choose)
    build: Callable[[Any], Any] | None = None   # task data -> request (choose: -> (flag, detail))
    take: Callable[[Any, Any], None] | None = None   # (task data, reply) -> None, on success
    deadline: Callable[[Any], float] | None = None   # task data -> s the reply may take
    fails: str = ""               # the task's failure when the flag is false and on_false is a branch


def table(rows) -> dict[str, Row]:
    return {r.state: r for r in rows}


def is_terminal(state: str) -> bool:
    return state in TERMINALS or state.startswith("!")


def run(a, s, watch) -> str | Pause:
    """One period of the machine in `s` (rows, state, task data `t`, the pending `call`).

    `watch` (watch.Watch) says which module a row needs is lost and whether a pending call is late."""
    t = s.t
    if not watch.settled(a) and getattr(s.rows.get(s.state), "operator", "") != "qarm":
        return Pause("step")   # a call given up on has not ended: only the halt (qarm) goes first
    if is_terminal(s.state):
        return finish(a, s)
    row = s.rows[s.state]
    if row.client == "":
        flag, detail = row.build(t)
        record(a, s, row, flag, 0.0, "" if flag else failure_name(row), detail)
        return follow(a, s, row, flag, detail)
    if s.call is None:
        if watch.awaited(a, row):
            return Pause("step")
        lost = watch.lost(a, row)
        if lost:
            return give_up(a, s, row, "imap::module_lost", f"{lost} is lost (no sign of life): not sent", 0.0)
        if watch.starting(a, row):
            return Pause("step")
        req = row.build(t)
        try:
            future = a.call(row.client, req)
        except GenomError as e:   # no server in the graph
            return give_up(a, s, row, "imap::module_lost", f"{e.name}: {e.detail}", 0.0)
        s.call = watch.sent(a, row, future, row.deadline(t))
        return Pause("step")
    call, seconds = s.call, time.monotonic() - s.call.sent
    if not call.future.done():
        lost = watch.lost(a, row, call.sent_at)
        if lost:
            return give_up(a, s, row, "imap::module_lost", f"{lost} was lost during {row.request} "
                           f"(restarted, or no sign of life for {watch.silent(lost):.1f} s)", seconds)
        late = watch.overdue(a, call)
        if late:
            watch.abandon(a, call)
            return give_up(a, s, row, "imap::timeout", f"{row.request} gave no reply: {late}", seconds)
        return Pause("step")
    s.call = None
    try:
        reply = call.future.result()
    except GenomError as e:   # the module left the graph before replying (the kit's deadline calls)
        return give_up(a, s, row, "imap::module_lost", f"{row.request}: {e.name}: {e.detail}", seconds)
    if not reply.success and "genom::no_server" in f"{reply.exception} {reply.detail}":
        # the module answered, but one it relies on is gone (e.g. xarm's /qarm/track)
        return give_up(a, s, row, "imap::module_lost", f"{row.request} failed: {reply.exception}: {reply.detail}",
                       seconds)
    record(a, s, row, reply.success, seconds, reply.exception, reply.detail)
    if reply.success and row.take:
        row.take(t, reply)
    return follow(a, s, row, reply.success, f"{row.operator} {row.request} failed: {reply.exception}: "
                  f"{reply.detail}")


def give_up(a, s, row, name: str, detail: str, seconds: float) -> str:
    """A module lost or late: the call fails, the robot is halted (`halt`), the task ends with `name`."""
    s.call = None
    record(a, s, row, False, seconds, name, detail)
    s.t.failure = s.t.failure or (name, detail)
    return goto(a, s, "failed" if row.operator == "qarm" else "halt")


def follow(a, s, row, flag: bool, detail: str) -> str:
    nxt = row.on_true if flag else row.on_false
    if not flag and failure_name(row) and s.t.failure is None:
        s.t.failure = (failure_name(row), detail)
    return goto(a, s, nxt)


def failure_name(row) -> str:
    """The task's failure when the row's flag is false ("" if the machine goes on: not a failure)."""
    return row.fails or (row.on_false[1:] if row.on_false.startswith("!") else "")


def goto(a, s, state: str) -> str:
    s.state = a.ids.state.state = state
    a.write("state", a.ids.state)
    return "step"


def record(a, s, row, flag, seconds, exception, detail):
    a.ids.state.calls.append(OperatorCall(state=row.state, name=row.operator, request=row.request,
                                          flag=bool(flag), seconds=float(seconds), exception=exception,
                                          detail=detail[:500]))
    a.rep.calls = list(a.ids.state.calls)


def finish(a, s):
    """The end of the task: the reply, the poster's last state; a failure raises its exception."""
    t = s.t
    a.rep.final_pose = t.obj().pose
    a.rep.target_pose = t.target
    a.rep.calls = list(a.ids.state.calls)
    if s.state == "done":
        a.ids.state.state = "done"
        a.write("state", a.ids.state)
        return ETHER
    name, detail = t.failure or (s.state.lstrip("!"), "")
    a.ids.state.state = "aborted" if name == "genom::interrupted" else name
    a.write("state", a.ids.state)
    raise GenomError(name, "; ".join(x for x in (detail, t.attached and t.whereabouts()) if x))
