"""The runtime of a declared `Component`: one rclpy node, the GenoM way.

- the control task is the rclpy executor: it answers control requests and validates every
  request at once; an execution request's service handler is a coroutine that awaits the end of
  its activity, so the executor keeps serving meanwhile;
- each execution task is a thread that runs its activities' codels every period;
- posters are latched publishers; `genom_state` lists activities and task statistics;
- built-ins `abort_activity` and `kill`.
"""
from __future__ import annotations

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
from rclpy.task import Future

from imap_interfaces.msg import ActivityInfo, GenomState, TaskInfo
from imap_interfaces.srv import AbortActivity, Kill

from .declaration import ETHER, Activity, BadInput, Component, Control, GenomError, Pause
from .msgconv import non_finite_fields

POSTER_QOS = QoSProfile(
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
)
MAX_TRANSITIONS = 1000  # codel transitions in one cycle before the kit forces a pause
STOP_TIMEOUT = 10.0  # s a built-in waits for interrupted activities to end
DISCOVERY_WAIT = 5.0  # s a request to another module waits for its server to be discovered


class Context:
    """What a codel sees: the module's internal data, its posters and inputs, and the request."""

    def __init__(self, module: "Module", req=None, rep=None):
        self.module = module
        self.ids = module.ids
        self.req = req
        self.rep = rep

    def write(self, poster: str, msg) -> None:
        self.module.write(poster, msg)

    def read(self, name: str):
        return self.module.read(name)

    def call(self, client: str, request):
        """Send a request to another module; returns a future (poll `done()` from a codel)."""
        return self.module.call(client, request)

    @property
    def params(self):
        return self.module.params

    def now(self) -> float:
        return time.monotonic()


class RunningActivity(Context):
    """One instance of an execution request (GenoM activity)."""

    def __init__(self, module, service: Activity, aid: int, req, rep, waits_for):
        super().__init__(module, req, rep)
        self.service = service
        self.id = aid
        self.state = service.start
        self.status = "waiting" if waits_for else "running"
        self.waits_for = waits_for  # activities it interrupted, which must end before it starts
        self.local = SimpleNamespace()
        self.started = module.node.get_clock().now().to_msg()
        self.stop_requested = False
        self.stopping = False
        self.done = Future()
        self.ended = threading.Event()

    @property
    def request(self) -> str:
        return self.service.name


class Module:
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
        self._next_id = 1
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

    def call(self, client: str, request):
        cli = self._clients[client]
        if not cli.service_is_ready() and not cli.wait_for_service(timeout_sec=DISCOVERY_WAIT):
            raise GenomError("genom::no_server", f"{cli.srv_name} does not answer after {DISCOVERY_WAIT:g} s")
        return cli.call_async(request)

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
        rep.exception = name if "::" in name else f"{self.component.name}::{name}"
        rep.detail = detail
        return rep

    def _control_handler(self, service: Control):
        def handler(req, rep):
            try:
                self._check(service, req)
                rep.success = True
                service.codel(Context(self, req, rep))
            except GenomError as e:
                return self._fail(rep, e.name, e.detail)
            except Exception as e:  # a bug in a codel must not kill the module
                self.node.get_logger().error(traceback.format_exc())
                return self._fail(rep, "genom::internal_error", f"{type(e).__name__}: {e}")
            return rep
        return handler

    def _activity_handler(self, service: Activity):
        async def handler(req, rep):
            try:
                self._check(service, req)
                act = self._start(service, req, rep)
            except GenomError as e:
                return self._fail(rep, e.name, e.detail)
            except Exception as e:
                self.node.get_logger().error(traceback.format_exc())
                return self._fail(rep, "genom::internal_error", f"{type(e).__name__}: {e}")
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
        """Run an activity's codels until it pauses or ends (called by its task thread)."""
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
                if isinstance(result, Pause):
                    self._set_state(act, result.state)
                    return
                self._set_state(act, result)
        except GenomError as e:
            self._end(act, e.name, e.detail)
        except Exception as e:
            self.node.get_logger().error(traceback.format_exc())
            self._end(act, "genom::internal_error", f"{type(e).__name__}: {e}")

    def _set_state(self, act, state):
        if state != act.state:
            act.state = state
            self._dirty = True

    def _end(self, act: RunningActivity, exception: str | None = None, detail: str = ""):
        rep = act.rep
        if exception is None:
            rep.success = True
        else:
            self._fail(rep, exception, detail)
        with self._lock:
            self._activities.pop(act.id, None)
        self._tasks[act.service.task].remove(act)
        act.ended.set()
        act.done.set_result(rep)
        self._wake_executor()
        self.publish_state()

    def _wake_executor(self):
        executor = self.node.executor
        if executor is not None:
            executor.wake()

    # built-ins ---------------------------------------------------------------------------------
    def stop(self, ids) -> list[RunningActivity]:
        with self._lock:
            victims = [self._activities[i] for i in ids if i in self._activities]
            for a in victims:
                a.stop_requested = True
        for a in victims:
            self._tasks[a.service.task].wake()
        return victims

    async def _await_end(self, victims) -> bool:
        deadline = time.monotonic() + STOP_TIMEOUT
        for a in victims:
            while not a.ended.is_set():
                if time.monotonic() > deadline:
                    return False
                await _sleep(self.node, 0.005)
        return True

    async def _abort_activity(self, req, rep):
        victims = self.stop([req.id])
        if not victims:
            return self._fail(rep, "genom::unknown_activity", f"no running activity {req.id}")
        if not await self._await_end(victims):
            return self._fail(rep, "genom::timeout", f"activity {req.id} did not stop in {STOP_TIMEOUT} s")
        rep.success = True
        return rep

    async def _kill(self, req, rep):
        with self._lock:
            ids = list(self._activities)
        victims = self.stop(ids)
        ok = await self._await_end(victims)
        rep.stopped = [a.id for a in victims]
        rep.success = ok
        if not ok:
            self._fail(rep, "genom::timeout", "some activities did not stop")
        self.killed.set()
        return rep

    # genom_state -------------------------------------------------------------------------------
    def state_msg(self) -> GenomState:
        with self._lock:
            acts = list(self._activities.values())
        msg = GenomState(stamp=self.node.get_clock().now().to_msg(), module=self.name)
        msg.activities = [ActivityInfo(id=a.id, request=a.request, state=a.state, status=a.status,
                                       started=a.started) for a in acts]
        msg.tasks = [t.info() for t in self._tasks.values()]
        msg.control_requests = [s.name for s in self.component.services if isinstance(s, Control)]
        msg.control_requests += ["abort_activity", "kill"]
        msg.execution_requests = [s.name for s in self.component.services if isinstance(s, Activity)]
        msg.posters = [p.name for p in self.component.posters] + ["genom_state"]
        return msg

    def publish_state(self):
        self._dirty = False
        self._last_state = time.monotonic()
        self._state_pub.publish(self.state_msg())

    def _publish_state_if_due(self):
        if self._dirty or time.monotonic() - self._last_state > 1.0:
            self.publish_state()

    def shutdown(self):
        for task in self._tasks.values():
            task.halt()
        for a in list(self._activities.values()):
            if not a.ended.is_set():
                a.done.set_result(self._fail(a.rep, "genom::interrupted", "module shut down"))
        self.node.destroy_node()


async def _sleep(node: Node, seconds: float):
    """Yield to the executor for about `seconds` without blocking it."""
    fut = Future()
    timer = node.create_timer(seconds, lambda: fut.done() or fut.set_result(None),
                              callback_group=ReentrantCallbackGroup())
    try:
        await fut
    finally:
        node.destroy_timer(timer)


class TaskThread(threading.Thread):
    """A GenoM execution task: runs its permanent codel and its activities every period."""

    def __init__(self, module: Module, decl):
        super().__init__(name=f"{module.name}.{decl.name}", daemon=True)
        self.module, self.decl = module, decl
        self._acts: list[RunningActivity] = []
        self._acts_lock = threading.Lock()
        self._wake = threading.Event()
        self._halt = False
        self.cycles = self.overruns = 0
        self.last_duration = self.max_duration = 0.0

    def add(self, act):
        with self._acts_lock:
            self._acts.append(act)
        self._wake.set()

    def remove(self, act):
        with self._acts_lock:
            if act in self._acts:
                self._acts.remove(act)

    def wake(self):
        self._wake.set()

    def halt(self):
        self._halt = True
        self._wake.set()
        if self.is_alive() and threading.current_thread() is not self:
            self.join(timeout=2.0)

    @property
    def period(self) -> float:
        if self.decl.period_parameter:
            return float(getattr(self.module.params, self.decl.period_parameter))
        return float(self.decl.period)

    def info(self) -> TaskInfo:
        return TaskInfo(name=self.decl.name, period=self.period, cycles=self.cycles,
                        overruns=self.overruns, last_duration=self.last_duration,
                        max_duration=self.max_duration)

    def run(self):
        period = self.period
        permanent = self.decl.permanent
        ctx = Context(self.module)
        next_cycle = time.monotonic()
        while not self._halt:
            t0 = time.monotonic()
            if permanent:
                try:
                    permanent(ctx)
                except Exception:
                    self.module.node.get_logger().error(traceback.format_exc())
            with self._acts_lock:
                acts = list(self._acts)
            for act in acts:
                self.module.step(act)
            duration = time.monotonic() - t0
            self.cycles += 1
            self.last_duration = duration
            self.max_duration = max(self.max_duration, duration)
            with self._acts_lock:
                idle = not self._acts
            if period > 0:
                if duration > period:
                    self.overruns += 1
                next_cycle = max(next_cycle + period, time.monotonic())
                if idle and not permanent:
                    self._wake.wait()  # nothing to run until an activity arrives
                    next_cycle = time.monotonic()
                else:
                    self._wake.wait(max(0.0, next_cycle - time.monotonic()))
            else:  # aperiodic: sleep until an activity arrives, else cycle at once (1 ms yield)
                self._wake.wait(None if idle and not permanent else 0.001)
            self._wake.clear()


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
