"""The supervisor's watch over the modules it calls: their signs of life and each request's deadline.

A module is alive while its `genom_state` poster keeps coming (the kit publishes it at least every
second); one silent for `LOST_AFTER` while the others were heard from is lost (its process died, or
it left the graph), and so is a call sent before the module's current process began (respawned by
`imap up`, it never had the call: its genom_state's `started` is later than the call). When every
module falls silent together, the supervisor is the one that hears nothing (its executor lags behind a
flood of /objmod/objects on a loaded machine): nobody is lost. A request may
take the deadline its row derives from the work; a motion (xarm) also its trajectory's duration on
the robot's clock (/qarm/state stamps, which run `time_scale` times faster than the wall's), once xarm
has published the trajectory it executes, and then a margin for the reply.

A call the supervisor gives up on (late, or the task aborted) is abandoned, not forgotten: it is
aborted as soon as its module lists it (a request still on its way is not listed yet), and the
machine waits for its end (at most CANCEL_WAIT) before it halts the robot and replies, so that no
motion it began outlives the task's reply.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

from genom import GenomError
from genom.convert import seconds
from imap_interfaces.srv import AbortActivity

LOST_AFTER = 6.0       # s without a module's genom_state
MOTION_MARGIN = 15.0   # s (wall clock) for the reply once the robot's clock has run the trajectory's duration
CANCEL_WAIT = 15.0     # s an abandoned call may take to be listed by its module, aborted and end
COMEBACK_WAIT = 30.0   # s a task waits for a module that died before it began to be heard again (respawned)
RESTART_SETTLE = 2.0   # s a respawned module is heard from before a request goes to it (its old process's
                       # DDS endpoints may linger until their lease ends: a request then goes nowhere)
MODULES = ("gp", "xarm", "fingm", "objmod", "qarm", "xarm2", "fingm2", "qarm2", "human")   # robot 2: <module>2
DRIVES = {"xarm": ("qarm",), "fingm": ("qarm",), "xarm2": ("qarm2",), "fingm2": ("qarm2",)}   # they move a qarm


@dataclass
class Call:
    client: str
    service: str          # the remote activity's name (e.g. track_path)
    future: object
    sent: float           # wall clock (monotonic)
    deadline: float       # s after `sent`
    trajectory: object    # xarm's trajectory poster when it was sent
    motion: tuple | None = None   # (robot time it started, its duration) once published
    over: float | None = None     # wall clock when the robot's clock passed the motion's end
    sent_at: float = 0.0          # the system clock when it was sent (the modules' activity stamps)
    abandoned: float | None = None   # monotonic: when the supervisor gave up on it
    aborted: tuple = ()           # the remote activity ids aborted


def stamp(msg) -> float:
    return seconds(msg.header.stamp) if msg is not None else 0.0


def duration(trajectory) -> float:
    d = trajectory.points[-1].time_from_start if trajectory.points else None
    return d.sec + 1e-9 * d.nanosec if d else 0.0


class Watch:
    """Signs of life of the modules (`life_<module>` inputs) and deadlines of calls (`sent`, `overdue`)."""

    def __init__(self, clients: dict[str, str], names: dict[str, str], heard: dict | None = None):
        self.clients = clients            # client -> the module parameter in its service ("gp")
        self.names = names                # module parameter -> instance name
        self.heard = {} if heard is None else heard   # module -> (its process's start, when first heard
                                          # (monotonic), a respawn), kept by the node across tasks
        self.began = time.time()          # the task's start (system clock, as the modules' stamps)
        self.seen = {m: (None, self.began) for m in MODULES}   # module -> (its latest genom_state, when
        self.abandoned: list[Call] = []   # it was published; never heard: the task's start)

    def _update(self, a):
        now = time.monotonic()
        for m, (msg, _) in self.seen.items():
            latest = a.read(f"life_{m}")
            if latest is not None and latest is not msg:
                self.seen[m] = (latest, seconds(latest.stamp))
                began, before = seconds(latest.started), self.heard.get(m)
                if before is None or before[0] != began:
                    self.heard[m] = (began, now, before is not None)

    def _began(self, m: str) -> float:
        """When module m's current process started (its genom_state's `started`, system clock)."""
        msg = self.seen[m][0]
        return seconds(msg.started) if msg is not None else -float("inf")

    def silent(self, name: str) -> float:
        m = next(k for k, v in self.names.items() if v == name)
        return time.time() - self.seen[m][1]

    def lost(self, a, row, since: float | None = None) -> str:
        """The instance name of a module the row needs that shows no sign of life, or whose process
        began after `since` (system clock: a call sent then is lost with the process) ("" if none)."""
        self._update(a)
        module, now = self.clients[row.client], time.time()
        for m in (module,) + DRIVES.get(module, ()):
            if since is not None and self._began(m) > since:
                return self.names[m]
            if self._silent(m, now):
                return self.names[m]
        return ""

    def starting(self, a, row) -> bool:
        """A module the row needs was heard from a new process (respawned) less than RESTART_SETTLE ago:
        wait before sending (from when it was heard, not when it spoke: discovery on a loaded machine may
        take longer than RESTART_SETTLE, and a reply to a client the server has not matched is dropped)."""
        self._update(a)
        module, now = self.clients[row.client], time.monotonic()
        return any(self.heard.get(m, (0, -1e9, False))[2] and now - self.heard[m][1] < RESTART_SETTLE
                   for m in (module,) + DRIVES.get(module, ()))

    def awaited(self, a, row) -> bool:
        """A module the row needs has been silent since before the task began (it died meanwhile: `imap
        up` respawns it), for less than COMEBACK_WAIT of the task: wait for its new process."""
        self._update(a)
        module, now = self.clients[row.client], time.time()
        return now - self.began < COMEBACK_WAIT and any(
            self._silent(m, now) and self.seen[m][1] < self.began for m in (module,) + DRIVES.get(module, ()))

    def _silent(self, m: str, now: float) -> bool:
        """No genom_state of module m published in the last LOST_AFTER (system clock) while the others
        published since."""
        last = self.seen[m][1]
        heard = max(t for k, (_, t) in self.seen.items() if k != m)   # the others' latest sign of life
        return now - last > LOST_AFTER and heard - last > LOST_AFTER

    def sent(self, a, row, future, deadline: float) -> Call:
        k = self.clients[row.client][len("xarm"):] if self.clients[row.client].startswith("xarm") else ""
        return Call(row.client, row.request.split()[0].rsplit("/", 1)[-1], future, time.monotonic(), deadline,
                    a.read(f"trajectory{k}"), sent_at=time.time())

    def abandon(self, a, call: Call) -> None:
        """Give up on a call: abort its remote activity now or once its module lists it (`settled`)."""
        call.abandoned = time.monotonic()
        self.abandoned.append(call)
        self.cancel(a, call)

    def settled(self, a) -> bool:
        """Every abandoned call has ended, or its module died (nothing of it is left to end: a respawned
        process never had it), or it waited CANCEL_WAIT; the others are aborted once listed."""
        self._update(a)
        now = time.monotonic()
        self.abandoned = [c for c in self.abandoned if not c.future.done() and not self._gone(a, c)
                          and now - c.abandoned < CANCEL_WAIT]
        for call in self.abandoned:
            self.cancel(a, call)
        return not self.abandoned

    def _gone(self, a, call: Call) -> bool:
        """The call's module died after it was sent: a new process since, or silent for LOST_AFTER."""
        m = self.clients[call.client]
        return self._began(m) > call.sent_at or self._silent(m, time.time())

    def cancel(self, a, call: Call) -> None:
        """Abort the remote activity of a call the supervisor gives up on (its module's genom_state
        names it, begun after the call was sent), so that, e.g., xarm does not start a motion after the
        robot was halted."""
        module = self.clients[call.client]
        state = a.read(f"life_{module}")
        for act in (state.activities if state else []):
            begun = act.started.sec + 1e-9 * act.started.nanosec
            if act.request == call.service and act.id not in call.aborted and begun > call.sent_at - 1.0:
                call.aborted += (act.id,)
                try:
                    a.call(f"abort_{module}", AbortActivity.Request(id=act.id))
                except GenomError:
                    pass   # no server: nothing left to abort

    def overdue(self, a, call: Call) -> str:
        """Why the call is past its deadline ("" if it is not)."""
        waited = time.monotonic() - call.sent
        module = self.clients[call.client]
        if module in ("xarm", "xarm2"):
            k = module[len("xarm"):]   # robot 2's xarm2 runs on qarm2's clock
            trajectory = a.read(f"trajectory{k}")
            if call.motion is None and trajectory is not None and trajectory is not call.trajectory:
                call.motion = (stamp(a.read(f"robot{k}")), duration(trajectory))
            if call.motion is not None:
                start, d = call.motion
                ran = stamp(a.read(f"robot{k}")) - start
                if ran > d and call.over is None:
                    call.over = time.monotonic()
                late = call.over is not None and time.monotonic() - call.over > MOTION_MARGIN
                return f"no reply {MOTION_MARGIN:g} s after the end of its {d:.1f} s motion (robot clock: " \
                       f"{ran:.1f} s)" if late else ""
        return f"{waited:.1f} s, deadline {call.deadline:.1f} s" if waited > call.deadline else ""
