"""IGP_op: interactive (double) grasps for a hand-over (thesis 4.6, Alg. 16): two grasps on one
object, one on each component of a decomposition, whose hands do not collide with each other.

The object is decomposed: first its approximate convex parts (Lien-Amato, the fast decomposition:
a bottle's body and neck, a mug's body and handle; at most PARTS; the small ones that touch merged,
so that a handle cut up by its own curvature is one component), two by two; then the inertial-axes pairs of
each of those parts (the pair across its length first, then the other two axes'), then the
halves' own pairs, up to LEVELS (a convex bar: its two halves). For each pair of components the random
grasp planner plans on each (frames from the component, contacts, quality and collisions of the
whole object, hand alone, checked along the straight approach it will make and opened there:
where the robots stand is decided later, by the exchange), and the pairs
of grasps, best first by their lower quality (each component planned once per hand), are checked hand against hand (coal: closed, and
each robot hand's way in and out past the other: Hands.apart). The first
pair of hands apart is the answer; "if the planner finds a grasp for a second manipulator, a human
will find it or even a better one". The second hand may be the human hand of 3.7.1 (human_hand).
"""
from __future__ import annotations

import itertools

import coal
import numpy as np

from imap_robots import collision, load
from imap_robots import params as P

from imap_robots.human_hand import FINGER_RADIUS, FINGERS, HumanHand

from . import approach_line, decomposition, human_hand, lien_amato
from .planner import Counts, plan
from .reach import HandChecker, finger_joints

LEVELS = 2          # inertial-axes decompositions in a row (the thesis' limit of tries)
CANDIDATES = 10     # grasps planned on each component
TRIES = 24          # pairs of components tried at most
PARTS = 12          # approximate convex parts at most (their worst pockets cut first)
HAND_WIDTH = {"gripper3": P.GRIPPER3_TIP_SPACING + 2 * P.GRIPPER3_TIP_RADIUS,   # m of the object a
              "barrett": 2 * P.BH_PALM_RADIUS,                                   # hand's fingers cover
              "human_hand": 2 * (FINGERS[1][1][1] + FINGER_RADIUS)}              # (index and middle)


def end_effector(name: str):
    """The hand IGP_op plans for: a robot model (imap_robots.load), or the human hand (3.7.1)."""
    return HumanHand() if name == HumanHand.end_effector else load(name)


def planner_of(hand):
    """The grasp planner of a hand: planner.plan, or the human hand's (human_hand.plan)."""
    return human_hand.plan if isinstance(hand, HumanHand) else plan


class Hands:
    """The two end effectors' geometries at grasp frames, checked against each other."""

    def __init__(self, robot_a, robot_b):
        self.sides = [r if isinstance(r, HumanHand) else HandChecker(r, []) for r in (robot_a, robot_b)]

    def _placed(self, side, grasp):
        if isinstance(side, HumanHand):
            return side.placed(grasp.frame, grasp.fingers)
        poses = grasp.frame @ side.placements(finger_joints(side.robot, grasp.fingers))
        return [(shape, coal.Transform3s(p[:3, :3].copy(), p[:3, 3].copy())) for shape, p in zip(side.shapes, poses)]

    def apart(self, grasp_a, grasp_b) -> bool:
        """Closed on the object, the two hands do not touch; and each robot's hand passes the other,
        closed there, on its way in (pre-shaped along its approach line: the receiver comes while the
        giver holds) and its way out (opened, back along that line: the giver leaves the receiver
        holding). Both ways for both hands: the machine may swap who gives."""
        placed = [self._placed(side, g) for side, g in zip(self.sides, (grasp_a, grasp_b))]
        if any(collision.collides_any(s, t, placed[1]) for s, t in placed[0]):
            return False
        return all(isinstance(side, HumanHand) or (
            approach_line.line_free(side, g.frame, g.fingers, other, approach_line.FINE)
            and approach_line.release_free(side, g.frame, g.fingers, other, approach_line.FINE))
            for side, g, other in ((self.sides[0], grasp_a, placed[1]), (self.sides[1], grasp_b, placed[0])))


def component_pairs(mesh, levels: int = LEVELS, threshold: float = 0.05):
    """Alg. 16's decompositions: the approximate convex parts of `mesh` two by two (largest
    first), then the three inertial-axes pairs of each part (or of `mesh`, convex), then those of
    each half, `levels` deep."""
    parts = lien_amato.graspable(lien_amato.decompose(mesh, threshold, max_parts=PARTS)[0], mesh.volume)
    if len(parts) > 1:
        yield from itertools.combinations(parts, 2)
    level = parts if len(parts) > 1 else [mesh]
    for _ in range(levels):
        halves = []
        for m in level:
            for pair in decomposition.inertial_axes_pairs(m):
                yield pair
                halves += pair
        level = halves


def object_pairs(obj, levels: int = LEVELS):
    """component_pairs of an object model, decomposed once per model (gP's world model keeps one per
    object id and revision): the pairs found so far are replayed, the decomposition goes on lazily."""
    memo = obj.__dict__.setdefault("_component_pairs", {})
    done, source = memo.setdefault(levels, ([], component_pairs(obj.mesh, levels)))
    for k in itertools.count():
        if k == len(done):
            pair = next(source, None)
            if pair is None:
                return
            done.append(pair)
        yield done[k]


def too_small(obj, robot_a, robot_b) -> str:
    """Why two hands cannot hold the object apart, if its length alone tells: "" otherwise."""
    need = HAND_WIDTH.get(robot_a.end_effector, 0.0) + HAND_WIDTH.get(robot_b.end_effector, 0.0)
    length = float(obj.extents.max())
    if length >= need:
        return ""
    return (f"the object is too small for two hands: {100 * length:.1f} cm long, and the two hands' fingers "
            f"cover {100 * need:.1f} cm side by side")


def _assignments(pairs, swap: bool):
    """Each pair of components as it comes, and (two different hands) the other way round too:
    the receiver's hand may hold what the giver's cannot (a bottle's body)."""
    for a, b in pairs:
        yield a, b
        if swap:
            yield b, a


def plan_double(robot_a, robot_b, obj, pose, obstacles=(), *, levels: int = LEVELS, **kw):
    """(grasp for robot_a, grasp for robot_b, the two components, pairs tried, counts), or None in
    place of the grasps when no pair of components gives two grasps whose hands are apart."""
    hands, counts, tried = Hands(robot_a, robot_b), Counts(), 0
    pairs = _assignments(object_pairs(obj, levels), robot_a.end_effector != robot_b.end_effector)
    planned = {}       # (side, component) -> grasps: a component is planned once per hand

    def grasps_on(side, robot, part):
        if (side, id(part)) not in planned:
            grasps, c = planner_of(robot)(robot, obj, pose, obstacles, free_hand=True, way_in=approach_line.FINE,
                                          collect=CANDIDATES, part=obj.part(part), later=False, **kw)
            counts.add(c)
            planned[side, id(part)] = grasps
        return planned[side, id(part)]

    for part_a, part_b in itertools.islice(pairs, TRIES):
        tried += 1
        found = []
        for side, robot, part in ((0, robot_a, part_a), (1, robot_b, part_b)):
            found.append(grasps_on(side, robot, part))
            if not found[-1]:
                break
        if len(found) < 2:
            continue
        pairs_found = sorted(itertools.product(*found), key=lambda p: -min(p[0].quality, p[1].quality))
        best = next((p for p in pairs_found if hands.apart(*p)), None)
        if best is not None:
            return best[0], best[1], (part_a, part_b), tried, counts
    return None, None, None, tried, counts
