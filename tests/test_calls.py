"""The kit's client side (genom.calls), without ROS: a request to a server seen ready for less than
SETTLE waits the rest of it (the reply path may not be matched yet: ros2/rmw_fastrtps#392); a server
ready for long is called at once; a server that left and came back (a restarted module) settles again."""
import pytest
from rclpy.task import Future

from genom import calls


class FakeClient:
    srv_name = "/fake/service"

    def __init__(self):
        self.ready, self.sent = False, 0

    def service_is_ready(self):
        return self.ready

    def wait_for_service(self, timeout_sec):
        return self.ready

    def remove_pending_request(self, future):
        pass

    def call_async(self, request):
        self.sent += 1
        return Future()


def test_a_first_request_waits_until_its_server_has_been_ready_for_settle(monkeypatch):
    clock, slept = [100.0], []
    monkeypatch.setattr(calls.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(calls.time, "sleep", lambda s: slept.append(s))
    cli = FakeClient()
    c = calls.Calls([cli])
    c.check()                                  # not ready yet: nothing noted
    cli.ready = True
    clock[0] += 0.2
    c.check()                                  # ready from now (100.2)
    clock[0] += 0.3
    c.send(cli, None)
    assert cli.sent == 1 and slept == pytest.approx([calls.SETTLE - 0.3])
    clock[0] += 10.0
    c.send(cli, None)                          # long ready: at once
    assert slept == pytest.approx([calls.SETTLE - 0.3])
    cli.ready = False
    c.check()                                  # it left the graph (its module restarts)
    cli.ready = True
    c.check()
    c.send(cli, None)                          # back: it settles again
    assert len(slept) == 2 and slept[1] == pytest.approx(calls.SETTLE) and cli.sent == 3
