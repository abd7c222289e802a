"""Requests a module sends to other modules, with deadlines (GenoM client side).

Each call's future is watched by the control task: it fails with `genom::timeout` once its
deadline passes, and with `genom::no_server` when the server leaves the graph (its node shut down,
or DDS noticed its process died) before replying. The late reply, if any, is then dropped.
"""
from __future__ import annotations

import threading
import time

from .declaration import GenomError

DISCOVERY_WAIT = 5.0  # s a request to another module waits for its server to be discovered


class Calls:
    """The pending requests of one module."""

    def __init__(self):
        self._pending: list[tuple] = []  # (client, future, deadline or None, timeout)
        self._lock = threading.Lock()

    def send(self, cli, request, timeout: float | None = None):
        if not cli.service_is_ready() and not cli.wait_for_service(timeout_sec=DISCOVERY_WAIT):
            raise GenomError("genom::no_server", f"{cli.srv_name} does not answer after {DISCOVERY_WAIT:g} s")
        future = cli.call_async(request)
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._lock:
            self._pending.append((cli, future, deadline, timeout))
        return future

    def check(self) -> None:
        """Fail the calls past their deadline or whose server left (run by the control task)."""
        now = time.monotonic()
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
