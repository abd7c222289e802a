"""The supervisor's watch over the modules it calls: their signs of life and each request's deadline.

A module is alive while its `genom_state` poster keeps coming (the kit publishes it at least every
second); one silent for `LOST_AFTER` is lost (its process died, or it left the graph). A request may
take the deadline its row derives from the work; a motion (xarm) also its trajectory's duration on
the robot's clock (/qarm/state stamps), once xarm has published the trajectory it executes.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

LOST_AFTER = 6.0       # s without a module's genom_state
MOTION_MARGIN = 10.0   # s (robot clock) beyond a trajectory's duration
MODULES = ("gp", "xarm", "fingm", "objmod", "qarm")
DRIVES = {"xarm": ("qarm",), "fingm": ("qarm",)}   # the modules whose requests move the robot through qarm


@dataclass
class Call:
    client: str
    future: object
    sent: float           # wall clock (monotonic)
    deadline: float       # s after `sent`
    trajectory: object    # xarm's trajectory poster when it was sent
    motion: tuple | None = None   # (robot time it started, its duration) once published


def stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec if msg is not None else 0.0


def duration(trajectory) -> float:
    d = trajectory.points[-1].time_from_start if trajectory.points else None
    return d.sec + 1e-9 * d.nanosec if d else 0.0


class Watch:
    """Signs of life of the modules (`life_<module>` inputs) and deadlines of calls (`sent`, `overdue`)."""

    def __init__(self, clients: dict[str, str], names: dict[str, str]):
        self.clients = clients            # client -> the module parameter in its service ("gp")
        self.names = names                # module parameter -> instance name
        now = time.monotonic()
        self.seen = {m: (None, now) for m in MODULES}

    def _update(self, a):
        now = time.monotonic()
        for m, (msg, _) in self.seen.items():
            latest = a.read(f"life_{m}")
            if latest is not None and latest is not msg:
                self.seen[m] = (latest, now)

    def silent(self, name: str) -> float:
        m = next(k for k, v in self.names.items() if v == name)
        return time.monotonic() - self.seen[m][1]

    def lost(self, a, row) -> str:
        """The instance name of a module the row needs that shows no sign of life ("" if none)."""
        self._update(a)
        module = self.clients[row.client]
        for m in (module,) + DRIVES.get(module, ()):
            if time.monotonic() - self.seen[m][1] > LOST_AFTER:
                return self.names[m]
        return ""

    def sent(self, a, row, future, deadline: float) -> Call:
        return Call(row.client, future, time.monotonic(), deadline, a.read("trajectory"))

    def overdue(self, a, call: Call) -> str:
        """Why the call is past its deadline ("" if it is not)."""
        waited = time.monotonic() - call.sent
        if self.clients[call.client] == "xarm":
            trajectory = a.read("trajectory")
            if call.motion is None and trajectory is not None and trajectory is not call.trajectory:
                call.motion = (stamp(a.read("robot")), duration(trajectory))
            if call.motion is not None:
                start, d = call.motion
                ran = stamp(a.read("robot")) - start
                return f"the {d:.1f} s motion still runs after {ran:.1f} s (robot clock)" \
                    if ran > d + MOTION_MARGIN else ""
        return f"{waited:.1f} s, deadline {call.deadline:.1f} s" if waited > call.deadline else ""
