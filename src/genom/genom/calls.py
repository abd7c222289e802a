"""Requests a module sends to other modules, with deadlines (GenoM client side).

Each call's future is watched by the control task: it fails with `genom::timeout` once its
deadline passes, and with `genom::no_server` when the server leaves the graph (its node shut down,
or DDS noticed its process died) before replying. The late reply, if any, is then dropped.

A server seen for less than SETTLE (this module just started, or the server's module was just
restarted) gets its request only once it has been ready that long: the request path may match
before the reply path, and rmw_fastrtps drops a reply whose client it has not matched within 100 ms
(ros2/rmw_fastrtps#392), leaving the caller waiting for a reply that never comes.
"""
from __future__ import annotations

import threading
import time

from .declaration import GenomError

DISCOVERY_WAIT = 5.0  # s a request to another module waits for its server to be discovered
SETTLE = 1.0          # s a server is seen ready before a first request goes to it


class Calls:
    """The pending requests of one module."""

    def __init__(self, clients=()):
        self._pending: list[tuple] = []  # (client, future, deadline or None, timeout)
        self._lock = threading.Lock()
        self._clients = list(clients)    # watched by `check`: since when each server is ready
        self._ready_since: dict = {}

    def send(self, cli, request, timeout: float | None = None):
        if not cli.service_is_ready() and not cli.wait_for_service(timeout_sec=DISCOVERY_WAIT):
            raise GenomError("genom::no_server", f"{cli.srv_name} does not answer after {DISCOVERY_WAIT:g} s")
        settle = SETTLE - (time.monotonic() - self._ready_since.setdefault(cli, time.monotonic()))
        if settle > 0:
            time.sleep(settle)
        future = cli.call_async(request)
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._lock:
            self._pending.append((cli, future, deadline, timeout))
        return future

    def check(self) -> None:
        """Fail the calls past their deadline or whose server left (run by the control task); note
        when each server became ready."""
        now = time.monotonic()
        for cli in self._clients:
            if cli.service_is_ready():
                self._ready_since.setdefault(cli, now)
            else:
                self._ready_since.pop(cli, None)
        with self._lock:
            pending, self._pending = self._pending, []
        keep = []
        for cli, future, deadline, timeout in pending:
            if future.done() or future.cancelled():
                continue
            if deadline is not None and now > deadline:
                error = GenomError("genom::timeout", f"{cli.srv_name}: no reply in {timeout:g} s")
            elif not cli.service_is_ready():
                error = GenomError("genom::no_server", f"{cli.srv_name} left the graph before replying")
            else:
                keep.append((cli, future, deadline, timeout))
                continue
            cli.remove_pending_request(future)
            future.set_exception(error)
        with self._lock:
            self._pending = keep + self._pending
