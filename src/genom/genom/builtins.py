"""The GenoM built-ins of every module: `abort_activity`, `kill`, the `genom_state` poster, and
the control task's watchdog (interrupted activities that do not end, calls past their deadline).

A mixin of `Module` (module.py): these methods use its activities, tasks and logger.
"""
from __future__ import annotations

import time

from imap_interfaces.msg import ActivityInfo, GenomState

from .context import RunningActivity
from .declaration import Activity, Control


class Builtins:
    def stop(self, ids) -> list[RunningActivity]:
        with self._lock:
            victims = [self._activities[i] for i in ids if i in self._activities]
            for a in victims:
                a.stop_requested = True
                a.stop_time = a.stop_time or time.monotonic()
        for a in victims:
            self._tasks[a.service.task].wake()
        return victims

    def _watchdog(self):
        """Fail the interrupted activities past their stop_timeout; expire calls (control task)."""
        now = time.monotonic()
        with self._lock:
            stuck = [a for a in self._activities.values()
                     if a.stop_time is not None and now - a.stop_time > a.service.stop_timeout]
        for a in stuck:
            detail = (f"did not stop within {a.service.stop_timeout:g} s of its interruption "
                      f"(in state {a.state!r})")
            self.node.get_logger().error(f"{a.request} #{a.id}: {detail}")
            fresh = type(a.rep)()  # the codel may still be writing into a.rep
            if hasattr(fresh, "activity_id"):
                fresh.activity_id = a.id
            self._end(a, "genom::internal_error", detail, rep=fresh)
        self._calls.check()

    async def _await_end(self, victims) -> None:
        """Until every victim ended: interrupted, or failed by the watchdog."""
        for a in victims:
            await a.done

    async def _abort_activity(self, req, rep):
        t0, number = time.monotonic(), self._request_number()
        victims = self.stop([req.id])
        if not victims:
            self._fail(rep, "genom::unknown_activity", f"no running activity {req.id}")
        else:
            await self._await_end(victims)
            rep.success = True
        self.log_outcome("abort_activity", number, rep, t0)
        return rep

    async def _kill(self, req, rep):
        t0, number = time.monotonic(), self._request_number()
        with self._lock:
            ids = list(self._activities)
        victims = self.stop(ids)
        await self._await_end(victims)
        rep.stopped = [a.id for a in victims]
        rep.success = True
        self.log_outcome("kill", number, rep, t0)
        self.killed.set()
        return rep

    # genom_state -------------------------------------------------------------------------------
    def state_msg(self) -> GenomState:
        with self._lock:
            acts = list(self._activities.values())
        msg = GenomState(stamp=self.node.get_clock().now().to_msg(), started=self.started, module=self.name)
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

