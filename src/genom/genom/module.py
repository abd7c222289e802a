"""The runtime of a declared `Component`: one rclpy node, the GenoM way.

- the control task is the rclpy executor: it answers control requests and validates every
  request at once; an execution request's service handler is a coroutine that awaits the end of
  its activity, so the executor keeps serving meanwhile;
- each execution task is a thread that runs its activities' codels every period (`task.py`); no
  codel of an activity ever runs on the executor, so control requests, `abort_activity` and
  `genom_state` answer while an activity computes;
- a request ends only with an exception its service `throws` (or a kit `genom::*` one): any
  other becomes `genom::internal_error` naming it; every outcome is logged on one line;
- a watchdog on the executor fails interrupted activities that do not end within their
  `stop_timeout` and requests to other modules past their deadline (`calls.py`);
- posters are latched publishers; `genom_state` lists activities and task statistics;
- built-ins `abort_activity` and `kill`.
"""
from __future__ import annotations

import sys
import threading
import time
import traceback
from types import SimpleNamespace

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_services_default)
from rclpy.service_introspection import ServiceIntrospectionState

from imap_core.errors import NamedError
from imap_interfaces.msg import GenomState
from imap_interfaces.srv import AbortActivity, Kill

from .builtins import Builtins
from .calls import DISCOVERY_WAIT, Calls  # noqa: F401  (DISCOVERY_WAIT: kept importable here)
from .context import Context, RunningActivity
from .declaration import STOP_TIMEOUT  # noqa: F401  (kept importable from here)
from .declaration import ETHER, Activity, BadInput, Component, Control, GenomError, Pause, declares, qualified
from .msgconv import non_finite_fields
from .task import TaskThread

POSTER_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
)
MAX_TRANSITIONS = 1000  # codel transitions in one cycle before the kit forces a pause
WATCHDOG_PERIOD = 0.05  # s between the control task's checks of stopping activities and calls
SWITCH_INTERVAL = 0.001  # s: a codel computing in Python hands the GIL to the executor this often


class Module(Builtins):
    """A running component instance: node `/<instance>` with its services, posters and tasks."""

    def __init__(self, component: Component, instance: str | None = None,
                 parameters: dict | None = None):
        self.component = component
        overrides = [Parameter(k, value=v) for k, v in (parameters or {}).items()]
        self.node = Node(instance or component.name, parameter_overrides=overrides)
        self.name = self.node.get_name()
        self.params = SimpleNamespace(**{
            key: self.node.declare_parameter(key, value).value
            for key, value in component.parameters.items()})
        self._lock = threading.RLock()
        self.data_lock = threading.RLock()  # guards `ids` shared by control codels and tasks
        self._calls = Calls()
        self._next_id = 1
        self._next_request = 1
        # the executor is one thread among the tasks': a codel computing in pure Python must not
        # hold the GIL for the default 5 ms at each of the executor's many hand-overs
        sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))
        self._activities: dict[int, RunningActivity] = {}
        self._inputs: dict[str, object] = {}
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
            self.node.create_subscription(inp.type, inp.topic.format(**fmt), self._input_cb(inp.name),
                                          POSTER_QOS, callback_group=group)
        self._clients = {c.name: self.node.create_client(c.type, c.service.format(**fmt),
                                                         callback_group=group)
                         for c in component.clients}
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
        self.node.create_timer(0.1, self._publish_state_if_due, callback_group=group)
        self.node.create_timer(WATCHDOG_PERIOD, self._watchdog, callback_group=group)
        for task in self._tasks.values():
            task.start()
        self.publish_state()

    def _introspect(self, service) -> None:
        """Every request and reply also goes out on `<service>/_service_event` (recorded in bags)."""
        service.configure_introspection(self.node.get_clock(), qos_profile_services_default,
                                        ServiceIntrospectionState.CONTENTS)

    # ports -------------------------------------------------------------------------------------
    def write(self, poster: str, msg) -> None:
        self._posters[poster].publish(msg)

    def read(self, name: str):
        """Last value received on input port `name` (None before the first)."""
        return self._inputs.get(name)

    def call(self, client: str, request, timeout: float | None = None):
        """A future of the reply; fails with genom::timeout / genom::no_server (see `calls.py`)."""
        return self._calls.send(self._clients[client], request, timeout)

    def _input_cb(self, name):
        def cb(msg):
            self._inputs[name] = msg
        return cb

    # requests ----------------------------------------------------------------------------------
    def _check(self, service, req):
        """The control task's parameter check: finiteness, then the service's own validator."""
        if not service.allow_nan:
            bad = non_finite_fields(req)
            if bad:
                raise BadInput(f"non-finite value in {', '.join(bad)}")
        if service.validate:
            service.validate(Context(self, req))

    def _fail(self, rep, name: str, detail: str):
        rep.success = False
        rep.exception = qualified(self.component.name, name)
        rep.detail = detail
        return rep

    def _failure(self, service, error: Exception) -> tuple[str, str]:
        """(exception, detail) a request of `service` ends with after `error`: a GenomError (or the
        plain functions' imap_core NamedError) it declares, else genom::internal_error naming what
        was raised (and logged)."""
        if isinstance(error, (GenomError, NamedError)):
            if declares(self.component.name, service, error.name):
                return error.name, error.detail
            name = qualified(self.component.name, error.name)
            self.node.get_logger().error(f"{service.name}: undeclared exception {name} "
                                         f"(not in its throws): {error.detail}")
            return "genom::internal_error", f"undeclared exception {name}: {error.detail}"
        self.node.get_logger().error(f"{service.name}: " + "".join(
            traceback.format_exception(type(error), error, error.__traceback__)))
        return "genom::internal_error", f"{type(error).__name__}: {error}"

    def log_outcome(self, request: str, number: int, rep, t0: float) -> None:
        """One line per request outcome, as ros2/demos nodes log: name, id, result, seconds."""
        outcome = "success" if rep.success else f"{rep.exception}: {rep.detail}"
        self.node.get_logger().info(f"{request} #{number}: {outcome} ({time.monotonic() - t0:.3f} s)")

    def _request_number(self) -> int:
        with self._lock:
            n, self._next_request = self._next_request, self._next_request + 1
        return n

    def _control_handler(self, service: Control):
        def handler(req, rep):
            t0, number = time.monotonic(), self._request_number()
            try:
                self._check(service, req)
                rep.success = True
                service.codel(Context(self, req, rep))
            except Exception as e:  # a bug in a codel must not kill the module
                self._fail(rep, *self._failure(service, e))
            self.log_outcome(service.name, number, rep, t0)
            return rep
        return handler

    def _activity_handler(self, service: Activity):
        async def handler(req, rep):
            t0 = time.monotonic()
            try:
                self._check(service, req)
                act = self._start(service, req, rep)
            except Exception as e:  # refused before it started: no activity id
                self._fail(rep, *self._failure(service, e))
                self.log_outcome(service.name, 0, rep, t0)
                return rep
            return await act.done
        return handler

    def _start(self, service: Activity, req, rep) -> RunningActivity:
        with self._lock:
            running = [a for a in self._activities.values() if not a.stop_requested]
            if service.name not in service.interrupts and any(a.request == service.name for a in running):
                raise GenomError("genom::busy", f"{service.name} is already running")
            victims = [a for a in running if a.request in service.interrupts]
            for a in victims:
                a.stop_requested = True
                a.stop_time = a.stop_time or time.monotonic()
            aid = self._next_id
            self._next_id += 1
            act = RunningActivity(self, service, aid, req, rep, victims)
            if hasattr(rep, "activity_id"):
                rep.activity_id = aid
            self._activities[aid] = act
        for a in victims:
            self._tasks[a.service.task].wake()
        self._tasks[service.task].add(act)
        self.publish_state()
        return act

    def step(self, act: RunningActivity) -> None:
        """Run an activity's codels until it pauses or ends (called by its task thread only: the
        executor, which answers control requests and abort_activity, never runs a codel)."""
        if not isinstance(threading.current_thread(), TaskThread):
            raise RuntimeError(f"{act.request}: activity codels run in their task, not on "
                               f"{threading.current_thread().name}")
        if act.ended.is_set():
            return
        if act.status == "waiting":
            if act.stop_requested:  # interrupted before it began: nothing of it to stop
                return self._end(act, "genom::interrupted", "interrupted before it started")
            if not all(v.ended.is_set() for v in act.waits_for):
                return
            act.status = "running"
        if act.stop_requested and not act.stopping:
            act.stopping, act.status = True, "stopping"
            if "stop" not in act.service.codels:
                return self._end(act, "genom::interrupted", "")
            act.state = "stop"
        try:
            for _ in range(MAX_TRANSITIONS):
                if act.state == ETHER:
                    if act.stopping:
                        return self._end(act, "genom::interrupted", "")
                    return self._end(act)
                codel = act.service.codels.get(act.state)
                if codel is None:
                    raise GenomError("genom::internal_error", f"no codel for state {act.state!r}")
                result = codel(act)
                if act.ended.is_set():  # failed by the watchdog while the codel ran
                    return
                if isinstance(result, Pause):
                    self._set_state(act, result.state)
                    return
                self._set_state(act, result)
        except Exception as e:
            self._end(act, *self._failure(act.service, e))

    def _set_state(self, act, state):
        if state != act.state:
            act.state = state
            self._dirty = True

    def _end(self, act: RunningActivity, exception: str | None = None, detail: str = "",
             rep=None):
        """Reply and forget the activity (once: the task and the watchdog may both try)."""
        with self._lock:
            if act.ended.is_set():
                return
            act.ended.set()
            self._activities.pop(act.id, None)
        rep = act.rep if rep is None else rep
        if exception is None:
            rep.success = True
        else:
            self._fail(rep, exception, detail)
        self._tasks[act.service.task].remove(act)
        self.log_outcome(act.request, act.id, rep, act.t0)
        act.done.set_result(rep)
        self._wake_executor()
        self.publish_state()

    def _wake_executor(self):
        executor = self.node.executor
        if executor is not None:
            executor.wake()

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
