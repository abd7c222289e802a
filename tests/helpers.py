"""Test helpers: start graphs as processes, call services and read posters from a client node."""
from __future__ import annotations

import os
import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from genom.module import POSTER_QOS as LATCHED   # the posters' QoS, as the kit declares it
from imap_cli.running import Running


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def bag_events(bag: str, types: dict):
    """{service: [(request or None, response or None)]} of a recorded run's service events, for the
    services of `types` ({service: srv type}), in log order, and the run's last /objmod/objects."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    from imap_interfaces.msg import Objects
    events, objects = {k: [] for k in types}, None
    with open(bag, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            name = channel.topic.removesuffix("/_service_event")
            if name in types:
                ev = deserialize_message(message.data, types[name].Event)
                events[name].append((ev.request[0] if ev.request else None, ev.response[0] if ev.response else None))
            elif channel.topic == "/objmod/objects":
                objects = deserialize_message(message.data, Objects)
    return events, objects


def scene_graph(scene: str, *extra: str, timeout: float = 300.0) -> "Graph":
    """The IMAP graph (graphs/imap.yaml) with ObjMod's world from `scene` (a scenes/ file); `timeout`
    s to come up (a loaded machine)."""
    return Graph(os.path.join(ROOT, "graphs", "imap.yaml"), "--timeout", str(timeout), "-p",
                 f"objmod.scene:={scene}", *extra, timeout=timeout)


class Graph(Running):
    """`imap up GRAPH` in its own process group (imap_cli.running); ready when it prints 'ready'."""

    def __init__(self, graph_file: str, *extra: str, timeout: float = 60.0, prefix=(), env=None,
                 grace: float = 10.0):
        """`prefix`: a command to run `imap up` under (e.g. `ip netns exec NS`); `env`: its environment
        (None: this one's); `grace`: seconds between SIGINT and SIGKILL at the end."""
        super().__init__([*prefix, "imap", "up", graph_file, *extra], timeout, env, grace)


class ClientNode:
    """A node spun in a background thread; blocking helpers with timeouts for tests."""

    def __init__(self, name: str = "imap_test_client"):
        if not rclpy.ok():
            rclpy.init()
        self.node = Node(f"{name}_{os.getpid()}")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._stop = False
        self.lock = threading.Lock()   # held while spinning: entities change only between spins
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()
        self._clients = {}

    def _spin(self):
        while not self._stop:
            with self.lock:
                self.executor.spin_once(timeout_sec=0.02)
            time.sleep(0.0005)   # let a waiting test thread take the lock

    def close(self):
        self._stop = True
        self._thread.join(timeout=2)
        self.node.destroy_node()
        rclpy.try_shutdown()

    def client(self, srv, name: str, timeout: float = 10.0):
        key = (srv, name)
        if key not in self._clients:
            with self.lock:
                self._clients[key] = self.node.create_client(srv, name)
        cli = self._clients[key]
        deadline = time.monotonic() + timeout
        while not cli.service_is_ready():
            if time.monotonic() > deadline:
                raise TimeoutError(f"service {name} not available after {timeout} s")
            time.sleep(0.01)
        return cli

    def call_async(self, srv, name: str, **fields):
        return self.client(srv, name).call_async(srv.Request(**fields))

    def call(self, srv, name: str, timeout: float = 30.0, **fields):
        return self.wait(self.call_async(srv, name, **fields), timeout)

    @staticmethod
    def wait(future, timeout: float = 30.0):
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError("no reply")
            time.sleep(0.002)
        return future.result()

    def latest(self, msg_type, topic: str, timeout: float = 10.0, where=lambda m: True):
        """The first message on a latched topic that satisfies `where` (a new subscription)."""
        got = []
        with self.lock:
            sub = self.node.create_subscription(msg_type, topic, lambda m: where(m) and got.append(m), LATCHED)
        try:
            deadline = time.monotonic() + timeout
            while not got:
                if time.monotonic() > deadline:
                    raise TimeoutError(f"nothing on {topic} in {timeout} s")
                time.sleep(0.005)
            return got[0]
        finally:
            with self.lock:   # never while the executor waits on it
                self.node.destroy_subscription(sub)
