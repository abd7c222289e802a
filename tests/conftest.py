"""Shared fixtures: graphs of real module processes (`imap up`) and a client node.

Every test talks over DDS on this machine only: make test sets ROS_DOMAIN_ID, a temporary
ROS_LOG_DIR and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; the defaults below cover a bare pytest.
"""
import os
import random
import tempfile

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(1, 100)))
os.environ.setdefault("ROS_LOG_DIR", tempfile.mkdtemp(prefix="imap-roslog-"))

import pytest  # noqa: E402

from helpers import ClientNode, Graph  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="session")
def client():
    node = ClientNode()
    yield node
    node.close()


@pytest.fixture
def demo_graph():
    """The demo module as its own process, started by `imap up`; stopped after the test."""
    with Graph(os.path.join(ROOT, "graphs", "demo.yaml")) as graph:
        yield graph
