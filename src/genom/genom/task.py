"""A GenoM execution task: a thread that runs its permanent codel and its activities every period."""
from __future__ import annotations

import threading
import time
import traceback

from imap_interfaces.msg import TaskInfo

from .context import Context


class TaskThread(threading.Thread):
    """A GenoM execution task: runs its permanent codel and its activities every period."""

    def __init__(self, module, decl):
        super().__init__(name=f"{module.name}.{decl.name}", daemon=True)
        self.module, self.decl = module, decl
        self._acts: list = []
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
