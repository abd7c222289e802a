"""demo: the kit's example module (like GenoM3's demo component), used by the kit's tests.

    component demo
      port out std::Float64 value;
      task main { period: 10 ms };
      function set_value(in value) throws bad_input;          -- control
      function get_value(out value);                          -- control
      activity wait(in duration) { task: main; codels start, main, stop (takes 0.2 s); throws too_long };
      activity hold(in duration) { task: main; interrupts: wait, hold };
      task slow { period: 50 ms };
      activity count(in duration) { task: slow; interrupts: count };  -- runs beside wait
"""
from types import SimpleNamespace

from std_msgs.msg import Float64

from imap_interfaces.srv import GetValue, SetValue, Wait

from . import ETHER, Activity, BadInput, Component, Control, GenomError, Pause, Poster, Task

MAX_WAIT = 3600.0


STOP_TIME = 0.2  # s the stop codel takes (as an arm decelerating), so interruption is observable


def init(m):
    m.write("value", Float64(data=0.0))
    return SimpleNamespace(value=0.0)


def check_value(c):
    if abs(c.req.value) > 100.0:
        raise BadInput(f"value {c.req.value} outside [-100, 100]")


def set_value(c):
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


component = Component(
    name="demo",
    init=init,
    posters=[Poster("value", Float64)],
    tasks=[Task("main", period=0.01), Task("slow", period=0.05)],
    services=[
        Control("set_value", SetValue, set_value, validate=check_value),
        Control("get_value", GetValue, get_value),
        Activity("wait", Wait, task="main", validate=check_duration, throws=["too_long"],
                 codels={"start": wait_start, "main": wait_main, "stop": wait_stop}),
        Activity("hold", Wait, task="main", interrupts=["wait", "hold"], validate=check_duration,
                 codels={"start": wait_start, "main": wait_main, "stop": wait_stop}),
        Activity("count", Wait, task="slow", interrupts=["count"], validate=check_duration,
                 codels={"start": wait_start, "main": wait_main}),
    ],
)


def main(args=None):
    from . import main as run

    run(component, args)
