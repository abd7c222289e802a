"""CT_op: is a grasp compatible with a placement (thesis 2.1.8)?

The grasp is fixed in the object's frame when the object is picked; placing the object at a target
pose puts the grasp frame at target x (object -> grasp). The grasp and the placement are compatible
when a collision-free whole-robot configuration holds the tool there: base placements sampled in
the grasp reachable zone (reach.base_placements), the PA10's analytic IK batched over them, and the
scene checked with the object attached to the hand (imap_robots.scene) a few millimetres above its
support (it is released from there), and the transfer's last straight segment into it free too: the
object lowered LIFT m onto its support (PP_op's lowering, motions.ends), within reach and clear.
"""
from __future__ import annotations

import numpy as np

from .motions import LIFT, line_from
from .reach import base_placements, reach_with_fingers

RELEASE_HEIGHT = 0.003   # m above the support when the hand opens


def placing_configuration(robot, scene, grasp_in_object: np.ndarray, target: np.ndarray, fingers,
                          seed: int = 0, start_base=None, count: int = 48, lowering: float = LIFT):
    """(configuration, tool frame) holding the object at `target` (4x4 world), or (None, tool).

    `scene` carries the held object attached at the grasp; `fingers` are the finger joint values;
    the object must come down `lowering` m onto the target in a straight line (0: not checked)."""
    tool = np.asarray(target, float) @ grasp_in_object
    tool[2, 3] += RELEASE_HEIGHT

    def lowered_into(q, data) -> bool:
        line = line_from(robot, q, np.array([0.0, 0.0, lowering]))
        return line is not None and all(scene.free(p, data) for p in line[1:])
    bases = base_placements(target[:3, 3], np.random.default_rng(seed), count, start_base)
    return reach_with_fingers(robot, scene, tool, fingers, bases, accept=lowered_into if lowering else None), tool
