"""fingm: closes the fingers until contact, opens them (thesis 3.6, 5.2.3), as a GenoM module.

`imap list --gen fingm` prints its declaration (the GenoM .gen text, rendered from `component`).

The contacts come from coal distances between the finger links and the object model (the
simulated counterpart of Jido's tactile fingertips); qarm's robot then moves its fingers there.
"""
from __future__ import annotations

from geometry_msgs.msg import Point, Vector3
from sensor_msgs.msg import JointState

from genom import ETHER, Activity, BadInput, Client, Component, GenomError, Input, Pause, Poster, Task
from imap_interfaces.msg import FingerContact, FingmState, Objects
from imap_interfaces.srv import Close, Goto, Open
from genom import convert
from imap_robots import load

from imap_robots import fingertip_placement as closing


def init(m):
    from types import SimpleNamespace

    robot = load(m.params.end_effector)
    return SimpleNamespace(robot=robot, contacts=[], object_id="")


def check_close(c):
    if not 0.0 <= c.req.intensity <= 1.0:
        raise BadInput(f"intensity {c.req.intensity} not in [0, 1]")
    if not c.req.object_id:
        v, f = convert.mesh_arrays(c.req.mesh)
        if len(v) == 0 or len(f) == 0:
            raise BadInput("no object: give object_id or a non-empty mesh")
        if f.min() < 0 or f.max() >= len(v):
            raise BadInput(f"mesh triangles index vertices outside 0..{len(v) - 1}")


def _object(a):
    """(vertices, faces, 4x4 pose) of the object to close on."""
    if not a.req.object_id:
        v, f = convert.mesh_arrays(a.req.mesh)
        return v, f, convert.pose_matrix(a.req.pose)
    objects, meshes = a.read("objects"), a.read("meshes")
    for obj in (objects.objects if objects else []):
        if obj.id == a.req.object_id:   # its mesh: /objmod/meshes' of its revision
            whole = next((m for m in (meshes.objects if meshes else [])
                          if m.id == obj.id and m.revision == obj.revision), None)
            if whole is not None:
                v, f = convert.mesh_of(whole)
                return v, f, convert.pose_matrix(obj.pose)
    known = [o.id for o in objects.objects] if objects else []
    raise GenomError("fingm::unknown_object", f"no object {a.req.object_id!r} with its mesh on /objmod/poses "
                     f"and /objmod/meshes (known: {known})")


def _current(a):
    state = a.read("state")
    if state is None:
        raise GenomError("fingm::no_robot_state", "nothing received on the qarm state poster yet")
    return convert.configuration(a.ids.robot, state)


def _move(a, q):
    robot = a.ids.robot
    names = list(robot.finger_names)
    target = JointState(name=names, position=[float(q[robot.index[n]]) for n in names])
    a.local.move = a.call("move_fingers", Goto.Request(target=target))
    return Pause("wait")


def _contact_msgs(contacts):
    return [FingerContact(finger=c.finger, position=c.position, contact=c.contact,
                          point=Point(x=float(c.point[0]), y=float(c.point[1]), z=float(c.point[2])),
                          normal=Vector3(x=float(c.normal[0]), y=float(c.normal[1]), z=float(c.normal[2])))
            for c in contacts]


def _publish(a, final: JointState):
    a.write("state", FingmState(end_effector=a.ids.robot.end_effector, object_id=a.ids.object_id,
                                joints=final, fingers=_contact_msgs(a.ids.contacts)))


def close_start(a):
    robot = a.ids.robot
    v, f, pose = _object(a)
    q = _current(a)
    q_grasp, contacts = closing.close(robot, q, v, f, pose)
    a.ids.contacts, a.ids.object_id = contacts, a.req.object_id
    a.rep.fingers = _contact_msgs(contacts)
    a.local.touched = any(c.contact for c in contacts)
    return _move(a, closing.squeezed(robot, q_grasp, contacts, a.req.intensity))


def wait(a):
    if not a.local.move.done():
        return Pause("wait")
    reply = a.local.move.result()
    if not reply.success:
        raise GenomError("fingm::execution_failed", f"{reply.exception}: {reply.detail}")
    a.rep.final = reply.final
    _publish(a, reply.final)
    if hasattr(a.local, "touched") and not a.local.touched:
        raise GenomError("fingm::no_contact", "every finger closed to its limit without touching")
    return ETHER


def open_start(a):
    a.ids.contacts, a.ids.object_id = [], ""
    return _move(a, closing.opened(a.ids.robot, _current(a)))


component = Component(
    name="fingm",
    parameters={"end_effector": "gripper3", "qarm": "qarm", "objmod": "objmod"},
    init=init,
    inputs=[Input("state", "/{qarm}/state", JointState, at_start=True),
            Input("objects", "/{objmod}/poses", Objects, at_start=True),
            Input("meshes", "/{objmod}/meshes", Objects, at_start=True)],
    clients=[Client("move_fingers", Goto, "/{qarm}/move_fingers")],
    posters=[Poster("state", FingmState)],
    tasks=[Task("fingers", period=0.01)],
    services=[
        Activity("close", Close, task="fingers", interrupts=["close", "open"], validate=check_close,
                 throws=["unknown_object", "no_robot_state", "no_contact", "execution_failed"],
                 codels={"start": close_start, "wait": wait}),
        Activity("open", Open, task="fingers", interrupts=["close", "open"],
                 throws=["no_robot_state", "execution_failed"],
                 codels={"start": open_start, "wait": wait}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
