"""`imap up GRAPH` as a child process (imap bag reissue, the tests' graphs): started in its own
process group, ready when it prints 'ready', stopped by SIGINT (as Ctrl-C) and, after a grace
period, SIGKILL of the whole group, so that nothing it started outlives it."""
from __future__ import annotations

import os
import signal
import subprocess
import threading
import time


class Running:
    def __init__(self, cmd: list[str], timeout: float = 60.0, env=None, grace: float = 10.0):
        """`cmd`: the command (e.g. ["imap", "up", graph, "--timeout", "60"]); `timeout`: s to wait
        for 'ready'; `env`: its environment (None: this one's); `grace`: s between SIGINT and SIGKILL."""
        self.cmd, self.timeout, self.env, self.grace = cmd, timeout, env, grace
        self.proc: subprocess.Popen | None = None
        self.lines: list[str] = []

    def start(self) -> "Running":
        """Start it and wait until it is ready; RuntimeError (with its output) if it ends or times out first."""
        self.proc = subprocess.Popen(self.cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True, start_new_session=True, env=self.env)
        ready = threading.Event()

        def read():
            for line in self.proc.stdout:
                self.lines.append(line)
                if "ready" in line and "not ready" not in line:
                    ready.set()
        threading.Thread(target=read, daemon=True).start()
        deadline = time.monotonic() + self.timeout
        while not ready.wait(0.05):
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError("graph did not come up:\n" + "".join(self.lines))
        return self

    def stop(self, grace: float | None = None) -> int:
        """SIGINT, then SIGKILL after `grace` s (default self.grace); its exit code."""
        grace = self.grace if grace is None else grace
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        return self.proc.returncode

    def close(self) -> None:
        """Stopped, and every process of its group killed."""
        self.stop()
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()
