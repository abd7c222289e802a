"""A module declared in one place, as in a GenoM3 `.gen` file.

A `Component` lists its posters (output ports), inputs (other modules' posters it reads), execution
tasks (with periods), and services: `Control` requests, answered at once by the control task, and
`Activity` requests, whose codels run in an execution task and whose reply is sent when the
activity ends. Codels are plain functions of a context; an activity codel returns the next state
(run at once), `Pause(state)` (resume at the task's next period) or `ETHER` (done), or raises
`GenomError` with one of the exceptions the service `throws`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

ETHER = "ether"  # GenoM's terminal state: the activity is over
STOP_TIMEOUT = 10.0  # s an interrupted activity may take to end before the kit fails it


def qualified(module: str, name: str) -> str:
    """An exception's full name: bare names belong to `module` ("no_path" -> "gp::no_path")."""
    return name if "::" in name else f"{module}::{name}"


def declares(module: str, service, name: str) -> bool:
    """May `service` of `module` end with exception `name`? The kit's `genom::*` always may."""
    full = qualified(module, name)
    return full.startswith("genom::") or full in {qualified(module, t) for t in service.throws}


@dataclass(frozen=True)
class Pause:
    """Codel result: yield the task until its next period, then resume in `state`."""

    state: str


class GenomError(Exception):
    """An exception a request replies with: `name` is `module::name` (or a bare name of the module)."""

    def __init__(self, name: str, detail: str = ""):
        super().__init__(f"{name}: {detail}" if detail else name)
        self.name = name
        self.detail = detail


class BadInput(GenomError):
    """Raised by validators: the request is refused before anything changes (`genom::bad_input`)."""

    def __init__(self, detail: str):
        super().__init__("genom::bad_input", detail)


@dataclass(frozen=True)
class Poster:
    """An output port: latched topic `/<instance>/<name>` (RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1)."""

    name: str
    type: type


@dataclass(frozen=True)
class Input:
    """An input port: another module's poster (absolute topic) read by this one; last value kept.

    `{parameter}` in the topic is replaced by that module parameter (e.g. "/{qarm}/state").
    `at_start`: its module writes it as it starts (a robot's state, ObjMod's world), so a codel's read
    of it, while its publisher exists and no value has arrived yet, waits for the first (module.py)."""

    name: str
    topic: str
    type: type
    at_start: bool = False


@dataclass(frozen=True)
class Client:
    """A request this module sends to another (GenoM: a client of that module's service).

    `{parameter}` in the service name is replaced by that module parameter."""

    name: str
    type: type
    service: str


@dataclass(frozen=True)
class Task:
    """An execution task: a thread running its activities' codels every `period` seconds.

    period 0 means aperiodic: the task runs only while it has activities, as fast as they go.
    `permanent(m)`, if given, runs every cycle (e.g. a servo loop writing a state poster).
    `period_parameter` names a module parameter (in seconds) that overrides `period`.
    """

    name: str
    period: float = 0.0
    permanent: Callable | None = None
    period_parameter: str | None = None


@dataclass(frozen=True)
class Control:
    """A control request: `codel(c)` fills `c.rep` at once; never blocked by activities.

    It may end only with an exception it `throws` (or a kit `genom::*` one): any other becomes
    `genom::internal_error` naming it."""

    name: str
    type: type
    codel: Callable
    validate: Callable | None = None
    throws: Sequence[str] = ()
    allow_nan: bool = False


@dataclass(frozen=True)
class Activity:
    """An execution request: codels {state: fn} run in `task`, starting at `start`.

    `interrupts` names the requests whose running activities are stopped before this one starts
    (they reply `genom::interrupted`); a request that does not interrupt itself is refused with
    `genom::busy` while an instance of it runs. An optional `stop` codel runs on interruption;
    an interrupted activity that has not ended `stop_timeout` s later is failed by the kit with
    `genom::internal_error` ("did not stop"). Like a control request, it may end only with an
    exception it `throws` or a kit `genom::*` one. `queues` names requests it waits behind instead:
    their running activities end as they would, then this one starts (a second stop of the arm
    waits for the first's brake, and neither replies `genom::interrupted`).
    """

    name: str
    type: type
    task: str
    codels: Mapping[str, Callable]
    interrupts: Sequence[str] = ()
    throws: Sequence[str] = ()
    validate: Callable | None = None
    allow_nan: bool = False
    start: str = "start"
    stop_timeout: float = STOP_TIMEOUT
    queues: Sequence[str] = ()


@dataclass(frozen=True)
class Component:
    """A GenoM module: the whole declaration. `init(m)` returns the internal data (ids, SDI)."""

    name: str
    services: Sequence[Control | Activity]
    posters: Sequence[Poster] = ()
    inputs: Sequence[Input] = ()
    clients: Sequence[Client] = ()
    tasks: Sequence[Task] = ()
    parameters: Mapping[str, Any] = field(default_factory=dict)
    init: Callable | None = None

    def __post_init__(self):
        names = [s.name for s in self.services]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: duplicate service names {names}")
        tasks = {t.name for t in self.tasks}
        for s in self.services:
            if isinstance(s, Activity):
                if s.task not in tasks:
                    raise ValueError(f"{self.name}.{s.name}: unknown task {s.task!r}")
                if s.start not in s.codels:
                    raise ValueError(f"{self.name}.{s.name}: no codel for state {s.start!r}")
                unknown = set(s.interrupts) - set(names)
                if unknown:
                    raise ValueError(f"{self.name}.{s.name}: interrupts unknown {sorted(unknown)}")
