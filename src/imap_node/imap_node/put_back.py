"""The put-back of the pick-and-place machine (issue 12): after a failure with the object held, it is
placed on a stable placement of the nearest support not tried whose placement the arm reaches
(CT_op), else at its start pose; the rows (`put_back...`) are in pick_and_place.PICK_AND_PLACE.
"""
from __future__ import annotations

import copy

import numpy as np

from genom.convert import pose_matrix, pose_msg as matrix_pose
from imap_interfaces.msg import Grasp
from imap_interfaces.srv import CheckCompatibility, StablePlacements


def _yaw(pose) -> float:
    q = pose.orientation
    return float(np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))) if q.w or q.z else 0.0


def _nearest_support(t):
    p = t.obj().pose.position
    left = [o for o in t.world.objects if o.support and o.id not in t.tried]
    if not left:
        return False, f"no support left to put {t.object_id} on (tried {', '.join(t.tried) or 'none'})"
    best = min(left, key=lambda o: np.hypot(o.pose.position.x - p.x, o.pose.position.y - p.y))
    t.tried.append(best.id)
    return True, f"{best.id}, the nearest support not tried"


def _spots(t, reply):
    t.spots, t.j, t.put_on = [p.pose for p in reply.placements], 0, t.tried[-1]


def _start_pose(t):
    if "its start pose" in t.tried:
        return False, f"{t.object_id} could not be put down anywhere"
    t.tried.append("its start pose")
    t.spots, t.j, t.put_on = [t.start], 0, "its start pose"
    return True, "the pose it was picked at"


def _next_spot(t):
    t.j += 1
    return (True, f"placement {t.j + 1} of {len(t.spots)}") if t.j < len(t.spots) else \
        (False, f"no placement on {t.put_on} is reachable")


def _held_grasp(t) -> Grasp:
    """The grasp as it is now: its frame moved with the object (ObjMod) since it was planned at `start`."""
    g, at = copy.deepcopy(t.grasps[t.k]), t.picked or t.start
    moved = pose_matrix(t.obj().pose) @ np.linalg.inv(pose_matrix(at))
    g.grasp_frame = matrix_pose(moved @ pose_matrix(g.grasp_frame))
    return g


def _check_spot(t):
    return CheckCompatibility.Request(object_id=t.object_id, grasp=_held_grasp(t), target=t.spots[t.j], seed=t.seed)


def _put_back_placements(t):
    p, o = t.obj().pose.position, t.obj()
    return StablePlacements.Request(object_id=t.object_id, support_id=t.tried[-1], near=p, yaw=_yaw(o.pose),
                                    max_placements=5)
