"""What a codel sees: the module's data and ports, the request, and the waiting helpers.

`Context` is given to control codels, validators, `init` and permanent codels; `RunningActivity`
(one instance of an execution request) to activity codels. An activity waits the GenoM way, by
returning `Pause` until what it waits for is there: `wait_reply` and `wait_poster` do that with a
deadline, so a codel never blocks its task.
"""
from __future__ import annotations

import threading
import time
from types import SimpleNamespace
from typing import TYPE_CHECKING, Callable

from rclpy.task import Future

from .declaration import Activity, GenomError, Pause

if TYPE_CHECKING:
    from .module import Module


class Context:
    """The module's internal data (`ids`, guarded by `lock`), its posters and inputs, the request."""

    def __init__(self, module: "Module", req=None, rep=None):
        self.module = module
        self.ids = module.ids
        self.lock = module.data_lock  # hold it while changing ids that another task also reads
        self.req = req
        self.rep = rep

    def write(self, poster: str, msg) -> None:
        self.module.write(poster, msg)

    def read(self, name: str):
        return self.module.read(name)

    def expect(self, name: str):
        """`read` of an input the request needs (a robot it names): waits for its first value (module.read)."""
        return self.module.read(name, expected=True)

    def call(self, client: str, request, timeout: float | None = None) -> Future:
        """Send a request to another module; returns a future (poll `done()` from a codel).

        The future fails with `genom::timeout` if no reply came in `timeout` s, and with
        `genom::no_server` if the server leaves the graph meanwhile (its `result()` raises)."""
        return self.module.call(client, request, timeout)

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
        self.t0 = time.monotonic()
        self.stop_requested = False
        self.stop_time: float | None = None  # when the stop was asked (monotonic)
        self.stopping = False
        self.done = Future()
        self.ended = threading.Event()
        self._waits: dict = {}

    @property
    def request(self) -> str:
        return self.service.name

    def wait_reply(self, client: str, request, timeout: float, state: str | None = None):
        """Codel helper: send `request` to `client` on the first call, then `Pause(state)` (the
        current state by default) until its reply arrives, which is returned. Raises
        `genom::timeout` after `timeout` s, `genom::no_server` if the server leaves the graph."""
        state = state or self.state
        key = ("reply", client, state)
        future = self._waits.get(key)
        if future is None:
            future = self._waits[key] = self.call(client, request, timeout)
        if not future.done():
            return Pause(state)
        del self._waits[key]
        return future.result()

    def wait_poster(self, name: str, until: Callable = lambda msg: True, timeout: float = 5.0,
                    state: str | None = None, on_timeout: Callable | None = None):
        """Codel helper: `Pause(state)` until input port `name` holds a value for which `until(value)`
        is true, then return that value. After `timeout` s: `on_timeout(value)` is returned if
        given (`value`: the last one received, None if none; it may raise the module's own
        exception), else `genom::timeout` is raised."""
        state = state or self.state
        key = ("poster", name, state)
        deadline = self._waits.setdefault(key, time.monotonic() + timeout)
        value = self.read(name)
        if value is not None and until(value):
            del self._waits[key]
            return value
        if time.monotonic() > deadline:
            del self._waits[key]
            if on_timeout is not None:
                return on_timeout(value)
            raise GenomError("genom::timeout", f"no suitable value on input {name!r} in {timeout:g} s"
                             + ("" if value is not None else " (nothing received)"))
        return Pause(state)
