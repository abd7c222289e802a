"""CT_op: is a grasp compatible with a placement (thesis 2.1.8)?

The grasp is fixed in the object's frame when the object is picked; placing the object at a target
pose puts the grasp frame at target x (object -> grasp). The grasp and the placement are compatible
when a collision-free whole-robot configuration holds the tool there: base placements sampled in
the grasp reachable zone (reach.base_placements), the PA10's analytic IK batched over them, and the
scene checked with the object attached to the hand (imap_robots.scene) a few millimetres above its
support (it is released from there), and the straight segments at it free too: the object lowered
LIFT m onto its support (PP_op's lowering, motions.ends), and, for a pick where the object rests
(`approach`: the hand-over's CT_op), the tool APPROACH m back along its Z (the straight approach),
each within reach and clear (the held object counted with the hand all along: conservative); and,
for a placement (`depart`), the retreat PP_op plans after the hand opened (DEPART m back along the
tool's Z) within reach.
"""
from __future__ import annotations

import numpy as np

from .motions import APPROACH, LIFT, line_from
from .reach import base_placements, reach_with_fingers

RELEASE_HEIGHT = 0.003   # m above the support when the hand opens


def placing_configuration(robot, scene, grasp_in_object: np.ndarray, target: np.ndarray, fingers,
                          seed: int = 0, start_base=None, count: int = 48, lowering: float = LIFT,
                          approach: float = 0.0, depart: float = 0.0):
    """(configuration, tool frame) holding the object at `target` (4x4 world), or (None, tool).

    `scene` carries the held object attached at the grasp; `fingers` are the finger joint values;
    the object must come down `lowering` m onto the target in a straight line, and the tool go
    `approach` m back along its Z (0: not checked), and `depart` m so within the arm's reach."""
    tool = np.asarray(target, float) @ grasp_in_object
    tool[2, 3] += RELEASE_HEIGHT

    def clear(q, data, offset) -> bool:
        line = line_from(robot, q, offset)
        return line is not None and all(scene.free(p, data) for p in line[1:])

    def lines_clear(q, data) -> bool:
        return (not lowering or clear(q, data, np.array([0.0, 0.0, lowering]))) and \
            (not approach or clear(q, data, -approach * tool[:3, 2]))
    bases = base_placements(target[:3, 3], np.random.default_rng(seed), count, start_base)
    reach_lines = [-depart * tool[:3, 2]] if depart else []
    return reach_with_fingers(robot, scene, tool, fingers, bases, lines=reach_lines, accept=lines_clear), tool
