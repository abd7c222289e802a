"""`imap up [GRAPH]`: start the graph's modules (separate processes, or one executor), wait until
each answers, supervise them, and shut them all down cleanly on Ctrl-C (the project's stand-in
for ros2 launch).

A graph file (YAML) maps instance names to modules:

    respawn: true          # defaults for every module (as ros2 launch's respawn, respawn_delay)
    respawn_delay: 1.0     # s before a dead module is started again
    respawn_limit: 5       # restarts of one module at most, then it stays dead
    modules:
      demo: {package: genom, executable: genom_demo, component: "genom.demo:component",
             parameters: {}, respawn: false}   # a module may override each default

A module that dies (a non-zero exit: a crash, kill -9) is restarted; the others keep running. A
module that exits cleanly (its kill request) is not. The modules share a run directory
(IMAP_RUN_DIR, removed at the end) where one may keep its state across a restart (qarm does).
"""
from __future__ import annotations

import ctypes
import importlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import rclpy
import yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from imap_interfaces.msg import GenomState
from imap_interfaces.srv import Kill

from .graph import POLL, cli_node

DEFAULT_GRAPH = os.path.join(os.environ.get("IMAP_ROOT", "."), "graphs", "imap.yaml")


RESPAWN = {"respawn": True, "respawn_delay": 1.0, "respawn_limit": 5}


def load_graph(path: str) -> dict[str, dict]:
    """The graph's modules, each with its respawn options (the graph's defaults filled in)."""
    with open(path) as f:
        graph = yaml.safe_load(f) or {}
    mods = graph.get("modules") or {}
    if not isinstance(mods, dict) or not mods:
        raise ValueError(f"{path}: no modules")
    defaults = {k: graph.get(k, v) for k, v in RESPAWN.items()}
    for name, spec in mods.items():
        missing = {"package", "executable", "component"} - set(spec or {})
        if missing:
            raise ValueError(f"{path}: module {name} lacks {sorted(missing)}")
        for key, value in defaults.items():
            spec.setdefault(key, value)
        if not isinstance(spec["respawn"], bool) or not float(spec["respawn_delay"]) >= 0 \
                or not isinstance(spec["respawn_limit"], int) or spec["respawn_limit"] < 0:
            raise ValueError(f"{path}: module {name}: respawn is true/false, respawn_delay s >= 0, "
                             "respawn_limit an integer >= 0")
    return mods


def ros_args(name: str, spec: dict) -> list[str]:
    args = ["--ros-args", "-r", f"__node:={name}"]
    for key, value in (spec.get("parameters") or {}).items():
        args += ["-p", f"{key}:={yaml.safe_dump(value, default_flow_style=True).strip()}"]
    return args


def executable(spec: dict) -> str:
    """Where `ros2 run <package> <executable>` would find the console script."""
    from ament_index_python.packages import get_package_prefix

    return os.path.join(get_package_prefix(spec["package"]), "lib", spec["package"], spec["executable"])


def wait_ready(names, timeout: float, alive=lambda: True) -> list[str]:
    """Wait until every module's services answer and its genom_state poster arrives.

    Returns the names that were not ready in time."""
    node = cli_node("up")
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    seen = set()
    clients = {n: node.create_client(Kill, f"/{n}/kill") for n in names}
    for n in names:
        node.create_subscription(GenomState, f"/{n}/genom_state", lambda m, n=n: seen.add(n), qos)
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline and alive():
            pending = [n for n in names if n not in seen or not clients[n].service_is_ready()]
            if not pending:
                return []
            rclpy.spin_once(node, timeout_sec=POLL)
        return [n for n in names if n not in seen or not clients[n].service_is_ready()]
    finally:
        node.destroy_node()


try:   # Linux: a child asks for SIGTERM when the process that started it dies (even by SIGKILL)
    _prctl = ctypes.CDLL(None, use_errno=True).prctl
except (AttributeError, OSError):
    _prctl = None
PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """preexec_fn of the processes `imap up` and `imap demo` start: they get SIGTERM when their starter
    dies, so a killed `imap demo` (a test's timeout) or `imap up` leaves no module behind."""
    if _prctl is not None:
        _prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def stop_processes(procs: dict[str, subprocess.Popen], grace: float = 5.0) -> None:
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    deadline = time.monotonic() + grace
    for p in procs.values():
        try:
            p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


class Supervisor:
    """The graph's module processes: started, restarted when they die (within their limits)."""

    def __init__(self, mods: dict, env: dict):
        self.mods, self.env = mods, env
        self.procs: dict[str, subprocess.Popen] = {}
        self.restarts = {n: 0 for n in mods}
        self.due: dict[str, float] = {}     # name -> monotonic time of its restart

    def start(self, name: str) -> None:
        spec = self.mods[name]
        self.procs[name] = subprocess.Popen([executable(spec)] + ros_args(name, spec), env=self.env,
                                            preexec_fn=die_with_parent)

    def check(self) -> None:
        """Schedule the restart of the modules that died; restart those whose delay is over."""
        now = time.monotonic()
        for name, p in self.procs.items():
            if p.returncode is None and p.poll() is not None and p.returncode != 0 and name not in self.due:
                spec = self.mods[name]
                if spec["respawn"] and self.restarts[name] < spec["respawn_limit"]:
                    self.due[name] = now + float(spec["respawn_delay"])
                    print(f"imap up: /{name} died ({p.returncode}); restarting in "
                          f"{float(spec['respawn_delay']):g} s", file=sys.stderr, flush=True)
                else:
                    print(f"imap up: /{name} died ({p.returncode}); not restarted (respawn "
                          f"{spec['respawn']}, {self.restarts[name]} restarts); the others go on",
                          file=sys.stderr, flush=True)
                    self.due[name] = float("inf")
        for name, when in list(self.due.items()):
            if when <= now:
                del self.due[name]
                self.restarts[name] += 1
                self.start(name)
                print(f"imap up: restarted /{name} (pid {self.procs[name].pid}, restart "
                      f"{self.restarts[name]})", flush=True)

    def all_ended(self) -> bool:
        """Every module exited and none will be restarted."""
        return all(p.poll() is not None for p in self.procs.values()) and \
            all(t == float("inf") for t in self.due.values())


def run_processes(mods: dict, timeout: float) -> int:
    stopping = {"now": False}

    def on_signal(signum, frame):
        stopping["now"] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    run_dir = tempfile.mkdtemp(prefix="imap-run-")
    sup = Supervisor(mods, dict(os.environ, IMAP_RUN_DIR=run_dir))
    try:
        for name in mods:
            sup.start(name)
        procs = sup.procs
        late = wait_ready(list(mods), timeout,
                          alive=lambda: not stopping["now"] and all(p.poll() is None for p in procs.values()))
        dead = [n for n, p in procs.items() if p.poll() is not None]
        if dead or late:
            if not stopping["now"]:
                print(f"imap up: not ready: {', '.join(dead + late)}", file=sys.stderr)
            return 0 if stopping["now"] else 1
        print(f"imap up: ready: {', '.join(f'/{n} (pid {p.pid})' for n, p in procs.items())}",
              flush=True)
        while not stopping["now"]:
            sup.check()
            if sup.all_ended():   # every module killed through its kill request, or dead for good
                return 0 if all(p.returncode == 0 for p in procs.values()) else 1
            time.sleep(0.1)
        return 0
    finally:
        stop_processes(sup.procs)
        shutil.rmtree(run_dir, ignore_errors=True)
        if rclpy.ok():
            rclpy.try_shutdown()


def run_single_process(mods: dict) -> int:
    from genom.module import Module, spin

    if not rclpy.ok():
        rclpy.init()
    modules = []
    for name, spec in mods.items():
        mod_name, attr = spec["component"].split(":")
        component = getattr(importlib.import_module(mod_name), attr)
        modules.append(Module(component, instance=name, parameters=spec.get("parameters") or {}))
    print(f"imap up: ready (single process): {', '.join('/' + n for n in mods)}", flush=True)
    spin(modules)
    rclpy.try_shutdown()
    return 0


def override(mods: dict, settings: list[str]) -> None:
    """Apply `instance.parameter:=value` settings (value in YAML) to the graph's modules."""
    for item in settings or []:
        key, sep, value = item.partition(":=")
        inst, dot, param = key.partition(".")
        if not sep or not dot or inst not in mods:
            raise ValueError(f"bad parameter setting {item!r}: use <module>.<parameter>:=<value> "
                             f"with a module of the graph ({', '.join(mods)})")
        mods[inst].setdefault("parameters", {})
        mods[inst]["parameters"] = dict(mods[inst]["parameters"] or {}, **{param: yaml.safe_load(value)})


def run(args) -> int:
    try:
        mods = load_graph(args.graph or DEFAULT_GRAPH)
        override(mods, args.param)
    except (OSError, ValueError) as e:
        print(f"imap up: {e}", file=sys.stderr)
        return 2
    if args.single_process:
        return run_single_process(mods)
    return run_processes(mods, args.timeout)


def run_wait(args) -> int:
    late = wait_ready([n.strip("/") for n in args.modules], args.timeout)
    if late:
        print(f"imap wait: not ready after {args.timeout:g} s: {', '.join(late)}", file=sys.stderr)
        return 1
    return 0
