"""The runtime of a declared `Component`: one rclpy node, the GenoM way.

- the control task is the rclpy executor: it answers control requests and validates every
  request at once; an execution request's service handler is a coroutine that awaits the end of
  its activity, so the executor keeps serving meanwhile;
- each execution task is a thread that runs its activities' codels every period (`task.py`); no
  codel of an activity ever runs on the executor, so control requests, `abort_activity` and
  `genom_state` answer while an activity computes;
- a request's life (checked, started, its codels stepped, its outcome: only an exception its
  service `throws`, else `genom::internal_error`; one log line each) is `requests.py`;
- a watchdog on the executor fails interrupted activities that do not end within their
  `stop_timeout` and requests to other modules past their deadline (`calls.py`);
- posters are latched publishers; `genom_state` lists activities and task statistics;
- built-ins `abort_activity` and `kill`.
"""
from __future__ import annotations

import sys
import threading
import time
from types import SimpleNamespace

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_services_default)
from rclpy.service_introspection import ServiceIntrospectionState

from imap_interfaces.msg import GenomState
from imap_interfaces.srv import AbortActivity, Kill

from .builtins import Builtins
from .calls import DISCOVERY_WAIT, Calls  # noqa: F401  (DISCOVERY_WAIT: kept importable here)
from .context import Context, RunningActivity
from .declaration import STOP_TIMEOUT  # noqa: F401  (kept importable from here)
from .declaration import Activity, Component
from .requests import Requests
from .task import TaskThread

POSTER_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
)
WATCHDOG_PERIOD = 0.1  # s between the control task's checks of stopping activities and calls (each a wake of
                       # the executor, which rebuilds its wait set in Python: ~2 ms of an idle module's CPU)
SWITCH_INTERVAL = 0.001  # s: a codel computing in Python hands the GIL to the executor this often
INPUT_WAIT = 10.0  # s a codel's read of an `at_start` input waits for a published poster's first value


class Module(Builtins, Requests):
    """A running component instance: node `/<instance>` with its services, posters and tasks."""

    def __init__(self, component: Component, instance: str | None = None,
                 parameters: dict | None = None):
        self.component = component
        overrides = [Parameter(k, value=v) for k, v in (parameters or {}).items()]
        self.node = Node(instance or component.name, parameter_overrides=overrides)
        self.name = self.node.get_name()
        self.started = self.node.get_clock().now().to_msg()   # this process (genom_state: a respawn is later)
        self.params = SimpleNamespace(**{
            key: self.node.declare_parameter(key, value).value
            for key, value in component.parameters.items()})
        self._lock = threading.RLock()
        self.data_lock = threading.RLock()  # guards `ids` shared by control codels and tasks
        self._next_id = 1
        self._next_request = 1
        # the executor is one thread among the tasks': a codel computing in pure Python must not
        # hold the GIL for the default 5 ms at each of the executor's many hand-overs
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))
        self._activities: dict[int, RunningActivity] = {}
        self._inputs: dict[str, object] = {}
        self._input_topics = {inp.name: inp.topic.format(**vars(self.params)) for inp in component.inputs}
        self._arrived = {inp.name: threading.Event() for inp in component.inputs if inp.at_start}
        self._dirty = True
        self.killed = threading.Event()
        self.ids = SimpleNamespace()
        # Reentrant: a coroutine awaiting its activity's end must not block the other services.
        self.group = group = ReentrantCallbackGroup()

        self._posters = {p.name: self.node.create_publisher(p.type, f"~/{p.name}", POSTER_QOS)
                         for p in component.posters}
        self._state_pub = self.node.create_publisher(GenomState, "~/genom_state", POSTER_QOS)
        fmt = vars(self.params)
        for inp in component.inputs:
            self.node.create_subscription(inp.type, self._input_topics[inp.name], self._input_cb(inp.name),
                                          POSTER_QOS, callback_group=group)
        self._clients = {c.name: self.node.create_client(c.type, c.service.format(**fmt),
                                                         callback_group=group)
                         for c in component.clients}
        self._calls = Calls(self._clients.values())
        if component.init:
            self.ids = component.init(Context(self)) or self.ids

        self._tasks = {t.name: TaskThread(self, t) for t in component.tasks}
        for service in component.services:
            handler = self._activity_handler(service) if isinstance(service, Activity) \
                else self._control_handler(service)
            self._introspect(self.node.create_service(service.type, f"~/{service.name}", handler,
                                                      callback_group=group))
        self._introspect(self.node.create_service(AbortActivity, "~/abort_activity",
                                                  self._abort_activity, callback_group=group))
        self._introspect(self.node.create_service(Kill, "~/kill", self._kill, callback_group=group))
        self._last_state = 0.0
        self.node.create_timer(WATCHDOG_PERIOD, self._control_tick, callback_group=group)   # one timer, one wake
        for task in self._tasks.values():
            task.start()
        self.publish_state()

    def _introspect(self, service) -> None:
        """Every request and reply also goes out on `<service>/_service_event` (recorded in bags)."""
        service.configure_introspection(self.node.get_clock(), qos_profile_services_default,
                                        ServiceIntrospectionState.CONTENTS)

    # ports -------------------------------------------------------------------------------------
    def write(self, poster: str, msg) -> None:
        """Publish a poster; a header left unstamped is stamped now (a poster's age: when it was written)."""
        header = getattr(msg, "header", None)
        if header is not None and not (header.stamp.sec or header.stamp.nanosec):
            header.stamp = self.node.get_clock().now().to_msg()
        self._posters[poster].publish(msg)

    def read(self, name: str, expected: bool = False):
        """Last value received on input port `name` (None before the first). A codel's read of an
        `at_start` input that is published but whose latched value has not arrived yet (discovery after
        start-up) waits for it, up to INPUT_WAIT s: a request is never served as if the graph had no
        robot state when it has one. `expected`: the request needs it (a robot it names), so the read
        waits up to INPUT_WAIT even before its publisher is discovered. The executor's reads never wait."""
        msg = self._inputs.get(name)
        if msg is None and name in self._arrived and isinstance(threading.current_thread(), TaskThread):
            if expected:
                self._arrived[name].wait(INPUT_WAIT)
            elif self.node.count_publishers(self._input_topics[name]) > 0:
                if not self._arrived[name].wait(INPUT_WAIT):
                    self._arrived[name].set()   # waited once: a poster that never comes is not waited for again
            msg = self._inputs.get(name)
        return msg

    def call(self, client: str, request, timeout: float | None = None):
        """A future of the reply; fails with genom::timeout / genom::no_server (see `calls.py`)."""
        return self._calls.send(self._clients[client], request, timeout)

    def _control_tick(self):
        """The control task's periodic work: the watchdog, and genom_state when due."""
        self._watchdog()
        self._publish_state_if_due()

    def _input_cb(self, name):
        def cb(msg):
            self._inputs[name] = msg
            if name in self._arrived:
                self._arrived[name].set()
        return cb

    def shutdown(self):
        for task in self._tasks.values():
            task.halt()
        for a in list(self._activities.values()):
            if not a.ended.is_set():
                a.done.set_result(self._fail(a.rep, "genom::interrupted", "module shut down"))
        self.node.destroy_node()


def spin(modules: list[Module], executor=None) -> None:
    """Spin modules until Ctrl-C or until all of them were killed."""
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    executor = executor or SingleThreadedExecutor()
    for m in modules:
        executor.add_node(m.node)
    try:
        while rclpy.ok() and not all(m.killed.is_set() for m in modules):
            executor.spin_once(timeout_sec=0.1)
        grace = time.monotonic() + 0.3  # let the kill reply leave before the node goes
        while rclpy.ok() and time.monotonic() < grace:
            executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for m in modules:
            m.shutdown()
        executor.shutdown()
