"""ObjMod's two-hand hold (thesis 2.4): an object attached to either robot's tool or to both; it
follows the robot that took it first while that one holds it, then the other; a refusal changes
nothing. And the scene file's second robot and human (objmod_node.agents, imap_robots.start)."""
import os

import numpy as np
import pytest

from objmod_node import scene_file
from objmod_node.errors import ObjmodError
from objmod_node.model import build
from objmod_node.world import World
from imap_robots.start import scene_start

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _at(x, y, z):
    p = np.eye(4)
    p[:3, 3] = (x, y, z)
    return p


@pytest.fixture
def world():
    import trimesh
    box = trimesh.creation.box((0.05, 0.05, 0.1))
    w = World()
    w.load(build("can", "box:", box.vertices, box.faces, _at(1.0, 0.0, 0.8)))
    return w


def test_both_robots_hold_it_and_it_follows_the_first_then_the_other(world):
    world.attach("can", _at(1.0, 0.0, 0.9), "qarm")
    world.attach("can", _at(1.0, 0.1, 0.8), "qarm2")          # the two-hand hold
    assert list(world.holders["can"]) == ["qarm", "qarm2"] and world.leader("can") == "qarm"
    assert world.follow(_at(1.0, 0.1, 1.0), "qarm2") == []     # not its leader: it does not move
    np.testing.assert_allclose(world.models["can"].pose[:3, 3], (1.0, 0.0, 0.8))
    world.detach("can", robot="qarm")                          # the giver lets go
    assert world.leader("can") == "qarm2" and "can" in world.attached
    assert world.follow(_at(1.0, 0.0, 1.0), "qarm") == []      # the giver's tool no longer moves it
    assert world.follow(_at(1.3, 0.1, 0.9), "qarm2") == ["can"]   # the receiver's does, as it took it
    np.testing.assert_allclose(world.models["can"].pose[:3, 3], (1.3, 0.0, 0.9), atol=1e-12)
    world.detach("can", robot="qarm2")
    assert "can" not in world.attached and "can" not in world.holders


def test_refusals_change_nothing(world):
    world.attach("can", _at(1.0, 0.0, 0.9), "qarm")
    with pytest.raises(ObjmodError) as e:
        world.attach("can", _at(0.0, 0.0, 0.9), "qarm")
    assert e.value.name == "objmod::attached"
    with pytest.raises(ObjmodError) as e:
        world.detach("can", robot="qarm2")
    assert e.value.name == "objmod::not_attached" and "held by qarm" in e.value.detail
    assert list(world.holders["can"]) == ["qarm"]
    np.testing.assert_allclose(world.attached["can"], np.linalg.inv(_at(1.0, 0.0, 0.9)) @ _at(1.0, 0.0, 0.8))
    world.detach("can")                                        # every holder lets go
    assert not world.holders and not world.attached


def test_the_hand_over_scene_places_robot_2_and_the_human():
    path = os.path.join(ROOT, "scenes", "handover.yaml")
    scene = scene_file.load(path)
    assert set(scene.robots) == {"qarm2"} and scene.human is not None
    base, arm = scene_start(path, "qarm2")
    np.testing.assert_allclose(base, scene.start_of("qarm2").base)
    np.testing.assert_allclose(scene_start(path, "qarm")[0], scene.robot_start.base)
    with pytest.raises(ValueError):
        scene_start(path, "qarm3")


def test_a_bad_robots_entry_is_refused(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("robots: {Robot 2: {base: [0, 0, 0]}}\n")
    with pytest.raises(ObjmodError) as e:
        scene_file.load(str(bad))
    assert e.value.name == "objmod::bad_scene"
    bad.write_text("robots: {qarm2: {base: [0, 0]}}\n")
    with pytest.raises(ObjmodError):
        scene_file.load(str(bad))


def test_objmod_s_requests_name_the_robot_and_its_poster_says_who_holds_it():
    """ObjMod's attach/detach codels and follow task (objmod_node.node), a context standing in for the module."""
    import threading
    from types import SimpleNamespace

    import trimesh
    from rclpy.clock import Clock

    from genom import GenomError, convert
    from imap_interfaces.srv import Attach, Detach
    from imap_robots import load
    from objmod_node import node as objmod
    from objmod_node.msgs import MessageCache

    robot = load("gripper3")

    def state(x):
        q = robot.neutral()
        q[robot.base_idx] = (x, 0.0, 0.0)
        return convert.joint_state(robot, q)

    box = trimesh.creation.box((0.05, 0.05, 0.1))
    world = World()
    world.load(build("can", "box:", box.vertices, box.faces, _at(1.0, 0.0, 0.8)))
    ids = SimpleNamespace(world=world, cache=MessageCache(), lock=threading.Lock(), writing=threading.Lock(),
                          last_states={}, mesh_keys=None, objects_stale=False,
                          robots={"qarm": (robot, "state"), "qarm2": (robot, "state2")})
    posters = {}
    c = SimpleNamespace(ids=ids, params=SimpleNamespace(qarm="qarm", human="human"),
                        inputs={"state": state(0.0), "state2": state(2.0)},
                        module=SimpleNamespace(node=SimpleNamespace(get_clock=Clock, count_subscribers=lambda topic: 1,
                                                                 get_fully_qualified_name=lambda: "/objmod")),
                        write=lambda name, msg: posters.__setitem__(name, msg))
    c.read = c.inputs.get

    def call(codel, req):
        c.req, c.rep = req, (Attach if isinstance(req, Attach.Request) else Detach).Response()
        codel(c)
        return next(o for o in posters["objects"].objects if o.id == "can")

    assert call(objmod.attach, Attach.Request(id="can")).held_by == ["qarm"]       # empty: the first robot
    held = call(objmod.attach, Attach.Request(id="can", robot="qarm2"))
    assert held.held_by == ["qarm", "qarm2"] and len(held.poses_in_tools) == 2 and held.attached
    with pytest.raises(GenomError) as e:
        call(objmod.attach, Attach.Request(id="can", robot="qarm7"))
    assert e.value.name == "genom::bad_input"
    assert call(objmod.detach, Detach.Request(id="can", robot="qarm")).held_by == ["qarm2"]
    c.inputs["state2"] = state(2.5)                  # robot 2 drives 0.5 m: the can goes with it
    objmod.follow(c)
    can = next(o for o in posters["objects"].objects if o.id == "can")
    assert abs(can.pose.position.x - 1.5) < 1e-6
    c.inputs["state"] = state(0.7)                   # robot 1 no longer holds it
    objmod.follow(c)
    assert abs(next(o for o in posters["objects"].objects if o.id == "can").pose.position.x - 1.5) < 1e-6
    # the human (its module's hand poster): no hand heard yet, then it takes it and the can follows its hand
    with pytest.raises(ObjmodError) as e:
        call(objmod.attach, Attach.Request(id="can", robot="human"))
    assert e.value.name == "objmod::no_robot_state"
    from geometry_msgs.msg import PoseStamped

    hand = PoseStamped(pose=convert.pose_msg(_at(1.5, 0.0, 0.9)))
    c.inputs["hand"] = hand
    assert call(objmod.attach, Attach.Request(id="can", robot="human")).held_by == ["qarm2", "human"]
    assert call(objmod.detach, Detach.Request(id="can", robot="qarm2")).held_by == ["human"]
    c.inputs["hand"] = PoseStamped(pose=convert.pose_msg(_at(1.5, 0.3, 0.9)))   # the hand moves 0.3 m along y
    objmod.follow(c)
    assert abs(next(o for o in posters["objects"].objects if o.id == "can").pose.position.y - 0.3) < 1e-6
    assert call(objmod.detach, Detach.Request(id="can")).held_by == []
