"""A request's life in a running module, the GenoM way: checked by the control task (finite
values, then the service's validator), started (an activity interrupts those it names, waits for
them to end, runs in its task), its codels stepped until they pause or end, and its outcome.

A request ends only with an exception its service `throws` (or a kit `genom::*` one): any other
becomes `genom::internal_error` naming it; every outcome is logged on one line, as ros2/demos
nodes log. A mixin of `Module` (module.py): these methods use its node, tasks and activities.
"""
from __future__ import annotations

import threading
import time
import traceback

from imap_core.errors import NamedError

from .context import Context, RunningActivity
from .declaration import ETHER, Activity, BadInput, Control, GenomError, Pause, declares, qualified
from .msgconv import non_finite_fields
from .task import TaskThread

MAX_TRANSITIONS = 1000  # codel transitions in one cycle before the kit forces a pause


class Requests:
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
            if service.name not in (*service.interrupts, *service.queues) and \
                    any(a.request == service.name for a in running):
                raise GenomError("genom::busy", f"{service.name} is already running")
            victims = [a for a in running if a.request in service.interrupts and a.request not in service.queues]
            ahead = [a for a in self._activities.values() if a.request in service.queues and not a.ended.is_set()]
            for a in victims:
                a.stop_requested = True
                a.stop_time = a.stop_time or time.monotonic()
            aid = self._next_id
            self._next_id += 1
            act = RunningActivity(self, service, aid, req, rep, victims + ahead)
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
