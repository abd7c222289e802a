"""genom: a GenoM-like module kit on rclpy.

The declaration (`declaration`: Component, Activity, Control, ...) is rendered as `.gen` text by
`render_gen` (`gen`); the runtime is `module` (the node: ports, tasks, spin), `requests` (a
request's life: checked, started, its codels stepped, its outcome), `builtins` (abort_activity,
kill, genom_state, the watchdog), `task` (execution tasks), `context` (what codels see, the
wait_reply / wait_poster helpers) and `calls` (client deadlines); `convert` is the one message <->
array layer.
"""
from .declaration import (ETHER, STOP_TIMEOUT, Activity, BadInput, Client, Component, Control, GenomError,
                          Input, Pause, Poster, Task, declares, qualified)
from .gen import render_gen

__all__ = ["ETHER", "STOP_TIMEOUT", "Activity", "BadInput", "Client", "Component", "Control", "GenomError",
           "Input", "Pause", "Poster", "Task", "declares", "main", "qualified", "render_gen"]


def main(component: Component, args=None) -> None:
    """Console-script entry of a module: run one instance until Ctrl-C or `kill`."""
    import rclpy

    from .module import Module, spin

    rclpy.init(args=args)
    try:
        spin([Module(component)])
    finally:
        rclpy.try_shutdown()
