"""IGP_op: interactive (double) grasps for a hand-over (thesis 4.6, Alg. 16): two grasps on one
object, one on each component of a decomposition, whose hands do not collide with each other.

The object is decomposed (inertial axes: the pair across its length first, then the other two
axes' pairs, then the parts' own pairs, up to LEVELS); for each pair of components the random
grasp planner plans on each (frames from the component, contacts, quality and collisions of the
whole object, hand alone: where the robots stand is decided later, by the exchange), and the pairs
of grasps, best first by their lower quality, are checked hand against hand (coal). The first
pair of hands apart is the answer; "if the planner finds a grasp for a second manipulator, a human
will find it or even a better one".
"""
from __future__ import annotations

import itertools

import coal
import numpy as np

from imap_robots import collision

from . import decomposition
from .planner import Counts, plan
from .reach import HandChecker, finger_joints

LEVELS = 2          # decompositions in a row (the thesis' limit of tries)
CANDIDATES = 10     # grasps planned on each component


class Hands:
    """The two end effectors' geometries at grasp frames, checked against each other."""

    def __init__(self, robot_a, robot_b):
        self.sides = [HandChecker(r, []) for r in (robot_a, robot_b)]

    def _placed(self, side, grasp):
        poses = grasp.frame @ side.placements(finger_joints(side.robot, grasp.fingers))
        return [(shape, coal.Transform3s(p[:3, :3].copy(), p[:3, 3].copy())) for shape, p in zip(side.shapes, poses)]

    def apart(self, grasp_a, grasp_b) -> bool:
        b = self._placed(self.sides[1], grasp_b)
        return not any(collision.collides_any(sa, ta, b) for sa, ta in self._placed(self.sides[0], grasp_a))


def component_pairs(mesh, levels: int = LEVELS):
    """Alg. 16's decompositions: the three inertial-axes pairs of `mesh`, then those of each part."""
    level = [mesh]
    for _ in range(levels):
        parts = []
        for m in level:
            for pair in decomposition.inertial_axes_pairs(m):
                yield pair
                parts += pair
        level = parts


def plan_double(robot_a, robot_b, obj, pose, obstacles=(), *, levels: int = LEVELS, **kw):
    """(grasp for robot_a, grasp for robot_b, the two components, pairs tried, counts), or None in
    place of the grasps when no pair of components gives two grasps whose hands are apart."""
    hands, counts, tried = Hands(robot_a, robot_b), Counts(), 0
    for part_a, part_b in component_pairs(obj.mesh, levels):
        tried += 1
        found = []
        for robot, part in ((robot_a, part_a), (robot_b, part_b)):
            grasps, c = plan(robot, obj, pose, obstacles, free_hand=True, collect=CANDIDATES, part=obj.part(part), **kw)
            counts.add(c)
            found.append(grasps)
        pairs = sorted(itertools.product(*found), key=lambda p: -min(p[0].quality, p[1].quality))
        best = next((p for p in pairs if hands.apart(*p)), None)
        if best is not None:
            return best[0], best[1], (part_a, part_b), tried, counts
    return None, None, None, tried, counts
