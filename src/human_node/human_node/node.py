"""human: the simplified human receiver of a hand-over (thesis 2.4, 3.7.1) as a GenoM module, so that
a test or a user can play the human. `imap list --gen human` prints its declaration.

The human stands where the scene file's `human: {pose: [x, y, theta]}` puts it (imap_robots.Human:
its body, its arm's reach shell, the hand of imap_robots.human_hand).
- poster `pose`: where it stands (x, y, yaw), and poster `hand`: its hand's grasp frame in the world
  (at rest beside the hip; on the object once it took it). ObjMod's object held by `human` follows it.
- `receive` (IMAP's request, an activity): object `id` is offered, the hand to take it at `pose` (its
  grasp frame: IGP_op's human_hand grasp at the exchange configuration). It ends when the human has
  it: after the human's `take` (or by itself `take_after` s after the offer, if that parameter is
  > 0), the hand reaches the grasp over `reach_time` s (the hand poster moving), then the reply.
  `human::not_taken` if nobody took it within `patience` s. (Type SetObjectPose: id, pose.)
- `take` (the human's decision, a control request): take what is offered now; `human::nothing_offered`
  if nothing is. (Type Close: `object_id` the object offered, or empty: whatever it is.)
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from geometry_msgs.msg import PoseStamped
from scipy.spatial.transform import Rotation, Slerp

from genom import ETHER, Activity, BadInput, Component, Control, GenomError, Pause, Poster, Task, convert
from imap_interfaces.srv import Close, SetObjectPose
from imap_robots.human import Human, planar_pose
from imap_robots.start import human_start

REST = (0.02, -0.26, 0.82)     # the hand at rest in the body frame: beside the right hip, palm inwards
REST_ROTATION = Rotation.from_euler("x", -np.pi / 2)   # its Z (out of the palm) towards the body (+y)


def rest_pose(human: Human) -> np.ndarray:
    local = np.eye(4)
    local[:3, :3], local[:3, 3] = REST_ROTATION.as_matrix(), REST
    return human.world @ local


def stamped(c, pose: np.ndarray) -> PoseStamped:
    msg = PoseStamped(pose=convert.pose_msg(pose))
    msg.header.frame_id, msg.header.stamp = "world", c.module.node.get_clock().now().to_msg()
    return msg


def init(m):
    pose = human_start(m.params.scene) if m.params.scene else np.asarray(m.params.pose, float)
    if pose.shape != (3,):
        raise RuntimeError(f"human: the pose parameter is [x, y, theta], got {list(pose)}")
    human = Human(tuple(float(v) for v in pose))
    ids = SimpleNamespace(human=human, hand=rest_pose(human), offer=None, taken=False)
    m.ids = ids
    m.write("pose", stamped(m, planar_pose(*human.pose)))
    m.write("hand", stamped(m, ids.hand))
    return ids


def check_receive(c):
    r = c.req
    if not r.id:
        raise BadInput("no object id")
    q = convert.quaternion(r.pose)
    p = r.pose.position
    if not np.isfinite([p.x, p.y, p.z, *q]).all() or abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise BadInput("the hand pose needs a finite position and a unit quaternion")


def receive_start(a):
    with a.lock:
        a.ids.offer, a.ids.taken = a.req.id, False
    a.local.t0, a.local.goal = a.now(), convert.pose_matrix(a.req.pose)
    return "main"


def receive_main(a):
    """Wait for the take (or take_after), at most `patience` s."""
    waited, after = a.now() - a.local.t0, float(a.params.take_after)
    if a.ids.taken or (after > 0 and waited >= after):
        a.local.reach_t0, a.local.start = a.now(), a.ids.hand.copy()
        return "reach"
    if waited > float(a.params.patience):
        with a.lock:
            a.ids.offer = None
        raise GenomError("human::not_taken", f"nobody took {a.req.id} in {a.params.patience} s (/human/take)")
    return Pause("main")


def receive_reach(a):
    """The hand goes from where it is to the grasp (straight line, slerp), then holds it there."""
    s = min(1.0, (a.now() - a.local.reach_t0) / max(float(a.params.reach_time), 1e-3))
    a0, a1 = a.local.start, a.local.goal
    pose = np.eye(4)
    pose[:3, 3] = (1 - s) * a0[:3, 3] + s * a1[:3, 3]
    pose[:3, :3] = Slerp([0, 1], Rotation.from_matrix([a0[:3, :3], a1[:3, :3]]))(s).as_matrix()
    with a.lock:
        a.ids.hand = pose
    a.write("hand", stamped(a, pose))
    if s < 1.0:
        return Pause("reach")
    with a.lock:
        a.ids.offer = None
    a.rep.detail = f"the human holds {a.req.id}"
    return ETHER


def receive_stop(a):
    with a.lock:
        a.ids.offer = None
    return ETHER


def take(c):
    offer, wanted = c.ids.offer, c.req.object_id
    if offer is None:
        raise GenomError("human::nothing_offered", "nothing is offered to the human (IMAP's /human/receive)")
    if wanted and wanted != offer:
        raise BadInput(f"{wanted!r} is not offered ({offer!r} is)")
    with c.lock:
        c.ids.taken = True
    c.rep.detail = f"the human takes {offer}"


component = Component(
    name="human",
    parameters={"scene": "", "pose": [0.0, 0.0, 0.0], "take_after": 0.0, "reach_time": 1.0, "patience": 300.0},
    init=init,
    posters=[Poster("pose", PoseStamped), Poster("hand", PoseStamped)],
    tasks=[Task("arm", period=0.05)],
    services=[
        Activity("receive", SetObjectPose, task="arm", validate=check_receive, interrupts=["receive"],
                 throws=["not_taken"], codels={"start": receive_start, "main": receive_main,
                                               "reach": receive_reach, "stop": receive_stop}),
        Control("take", Close, take, throws=["nothing_offered"]),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
