"""demo: the kit's example module (like GenoM3's demo component), used by the kit's tests.

`imap list --gen demo` prints its declaration. Beside set_value/get_value and the wait/hold/count
activities (interruption, busy, two tasks), each remaining request exercises one kit feature:
compute (a long pure-Python codel beside control requests), stuck (a stop codel that never ends),
undeclared (an exception not in its throws), relay (a request to another module with a deadline),
watch (waiting for a poster).
"""
from types import SimpleNamespace

from std_msgs.msg import Float64

from imap_interfaces.srv import GetValue, SetValue, Wait

from . import ETHER, Activity, BadInput, Client, Component, Control, GenomError, Input, Pause, Poster, Task

MAX_WAIT = 3600.0
RELAY_MARGIN = 1.0  # s relay waits for its peer beyond the duration asked
STUCK_STOP = 1.0  # s compute and stuck get to stop before the kit fails them


STOP_TIME = 0.2  # s the stop codel takes (as an arm decelerating), so interruption is observable


def init(m):
    m.write("value", Float64(data=0.0))
    return SimpleNamespace(value=0.0)


def check_value(c):
    if abs(c.req.value) > 100.0:
        raise BadInput(f"value {c.req.value} outside [-100, 100]")


def set_value(c):
    with c.lock:
        c.ids.value = c.rep.value = c.req.value
    c.write("value", Float64(data=c.req.value))


def get_value(c):
    c.rep.value = c.ids.value


def check_duration(c):
    if c.req.duration < 0.0:
        raise BadInput(f"duration {c.req.duration} < 0")


def wait_start(a):
    if a.req.duration > MAX_WAIT:
        raise GenomError("too_long", f"{a.req.duration} s > {MAX_WAIT} s")
    a.local.t0 = a.now()
    return "main"


def wait_main(a):
    a.rep.elapsed = a.now() - a.local.t0
    return ETHER if a.rep.elapsed >= a.req.duration else Pause("main")


def wait_stop(a):
    """Interrupted: come to rest over STOP_TIME seconds, then end."""
    if not hasattr(a.local, "stop_at"):
        a.local.stop_at = a.now() + STOP_TIME
    a.rep.elapsed = a.now() - getattr(a.local, "t0", a.now())
    return ETHER if a.now() >= a.local.stop_at else Pause("stop")


def compute(a):
    """One codel computing in pure Python for `duration` s (holding the GIL, ignoring stops)."""
    t_end = a.now() + a.req.duration
    while a.now() < t_end:
        sum(i * i for i in range(1000))
    a.rep.elapsed = a.now() - a.t0
    return ETHER


def never_stops(a):
    return Pause("stop")


def undeclared(a):
    raise GenomError("not_declared", "raised by a codel although wait does not throw it")


def relay(a):
    """Ask the peer module to wait `duration` s, with a deadline of duration + RELAY_MARGIN."""
    reply = a.wait_reply("peer_wait", Wait.Request(duration=a.req.duration),
                         timeout=a.req.duration + RELAY_MARGIN)
    if isinstance(reply, Pause):
        return reply
    if not reply.success:
        raise GenomError("peer_failed", f"{reply.exception}: {reply.detail}")
    a.rep.elapsed = reply.elapsed
    return ETHER


def watch(a):
    """Wait up to `duration` s for the value poster to hold a positive value."""
    msg = a.wait_poster("value", until=lambda m: m.data > 0.0, timeout=a.req.duration)
    if isinstance(msg, Pause):
        return msg
    a.rep.elapsed = a.now() - a.t0
    return ETHER


component = Component(
    name="demo",
    init=init,
    posters=[Poster("value", Float64)],
    inputs=[Input("value", "/{watched}/value", Float64, at_start=True)],
    clients=[Client("peer_wait", Wait, "/{peer}/wait")],
    parameters={"peer": "demo_peer", "watched": "demo"},
    tasks=[Task("main", period=0.01), Task("slow", period=0.05), Task("work")],
    services=[
        Control("set_value", SetValue, set_value, validate=check_value),
        Control("get_value", GetValue, get_value),
        Activity("wait", Wait, task="main", validate=check_duration, throws=["too_long"],
                 codels={"start": wait_start, "main": wait_main, "stop": wait_stop}),
        Activity("hold", Wait, task="main", interrupts=["wait", "hold"], validate=check_duration,
                 codels={"start": wait_start, "main": wait_main, "stop": wait_stop}),
        Activity("count", Wait, task="slow", interrupts=["count"], validate=check_duration,
                 codels={"start": wait_start, "main": wait_main}),
        Activity("compute", Wait, task="work", validate=check_duration, stop_timeout=STUCK_STOP,
                 codels={"start": compute}),
        Activity("stuck", Wait, task="main", validate=check_duration, stop_timeout=STUCK_STOP,
                 codels={"start": wait_start, "main": wait_main, "stop": never_stops}),
        Activity("undeclared", Wait, task="main", throws=["too_long"], codels={"start": undeclared}),
        Activity("relay", Wait, task="main", validate=check_duration, throws=["peer_failed"],
                 codels={"start": relay}),
        Activity("watch", Wait, task="main", validate=check_duration, codels={"start": watch}),
    ],
)


def main(args=None):
    from . import main as run

    run(component, args)
