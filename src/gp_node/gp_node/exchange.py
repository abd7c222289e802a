"""Exchange configurations of a hand-over (thesis 2.4.1, Alg. 4-6, Fig. 2.7-2.8).

The giver, the object and the receiver form a parallel mechanism closed by the ground: the object
is the active platform q_P, each arm a passive chain closed on its grasp frame by the PA10's
analytic IK (the human: the reachable shell of its arm, imap_robots.human). Alg. 6, vectorised
over a batch of samples:
1. the mobile bases (active chains): placed in a disc of `radius` about their current poses,
   facing the partner, side-on or as they are;
2. q_P: an orientation, then each chain's workspace as a sphere about its shoulder, shifted by the
   rotated grasp -> wrist offset (so the wrist, not just the object, is within reach); x_P, y_P in
   the rectangle of the spheres' projections, z_P in the interval I_z of the vertical line through
   (x_P, y_P) with every sphere;
3. SINGLE_LOOP_RLG: the PA10's analytic IK of the giver's chain, then of the receiver's where the
   giver's closed (batched), joint limits, the wrist not folded onto the forearm;
4. ranked by base travel (turn-drive-turn time) less the arms' manipulability (Yoshikawa), then
   checked in that order with coal: each robot with the object attached at its grasp against the
   world, itself and the object (but its own hand), then the two robots (the human's body, hand and
   arm) against each other; then the straight motions the exchange executes (motions.ends): the
   receiver robot's approach, pre-shaped, and the giver's retreat, opened, APPROACH m back along
   their tools' Z, within reach and free of the world, themselves and the other standing at the
   exchange (the hands against the object along those lines: IGP_op's way_in), and the giver's
   transfer coming down LIFT m onto the exchange with the object.
The valid configurations are kept per scene in an ExchangeRoadmap (Fig. 2.8's learning phase) for
the next request.
"""
from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field

import coal
import numpy as np

from imap_robots import pa10_ik
from imap_robots.fingertip_placement import opened
from imap_robots.human import Human
from imap_robots.scene import Scene

from .motions import APPROACH, LIFT, line_from, preshape

from .exchange_sampling import (ARM_REACH, close_chain, manipulability, sample_bases, sample_object_poses,  # noqa: F401
                                travel_time, workspace)

W_REF = pa10_ik.A2 * pa10_ik.D4 * ARM_REACH  # |det J| scale of the PA10 (its best is about this)
MANIPULABILITY_WEIGHT = 2.0                  # s of base travel a unit of min(w) / W_REF is worth
BATCH = 1024                                 # samples of q_P per round
ROUNDS = 4                                   # rounds before giving up


@dataclass
class Side:
    """One chain of the hand-over: a robot (imap_robots.Robot) or a Human, its grasp on the object
    (4x4, object -> tool / hand frame), its current base pose (x, y, theta; the human's is its
    pose) and finger joint values at the grasp (robot.finger_idx order; default open; the human's:
    imap_robots.human_hand's values, default None: the palm alone)."""
    agent: object
    grasp: np.ndarray
    base: np.ndarray | None = None
    fingers: np.ndarray | None = None

    def __post_init__(self):
        self.grasp = np.asarray(self.grasp, float)
        if self.human:
            self.base = np.asarray(self.agent.pose, float)
            self.fingers = None if self.fingers is None else np.asarray(self.fingers, float)
        else:
            self.base = np.asarray(self.base, float)
            self.fingers = self.agent.open_fingers() if self.fingers is None else np.asarray(self.fingers, float)
        if self.grasp.shape != (4, 4) or self.base.shape != (3,) or not np.isfinite(self.grasp).all() \
                or not np.isfinite(self.base).all():
            raise ValueError("a side needs a finite 4x4 grasp and an (x, y, theta) base")
        if not self.human and self.fingers.shape != (len(self.agent.finger_idx),):
            raise ValueError(f"{self.agent.end_effector} has {len(self.agent.finger_idx)} finger joints")

    @property
    def human(self) -> bool:
        return isinstance(self.agent, Human)


@dataclass
class ExchangeConfiguration:
    object_pose: np.ndarray          # 4x4 world
    giver: np.ndarray                # the giver's whole configuration (robot.names order)
    receiver: np.ndarray | None      # the receiver robot's, None for the human
    receiver_hand: np.ndarray        # 4x4 world: the receiver's tool / hand grasp frame
    travel: np.ndarray               # (2,) s of base motion (giver, receiver) from the current poses
    manipulability: np.ndarray       # (2,) Yoshikawa's |det J| of the arms (NaN for the human)
    cost: float = 0.0


@dataclass
class ExchangeCounts:
    sampled: int = 0
    outside_workspaces: int = 0      # the chains' workspace spheres do not meet (rectangle, I_z)
    giver_unreachable: int = 0       # no IK solution within the joint limits, wrist unfolded (or for
    receiver_unreachable: int = 0    # the straight retreat / approach from there)
    giver_collides: int = 0          # with the world, itself or the object (the human's body), at the
    receiver_collides: int = 0       # exchange or on the straight retreat / approach
    agents_collide: int = 0          # the giver with the receiver (the human's hand or arm), likewise
    unchecked: int = 0               # closed chains not collision-checked (enough were valid)
    valid: int = 0
    from_roadmap: int = 0
    seconds: float = 0.0

    def summary(self) -> str:
        return (f"{self.sampled} object poses sampled: {self.outside_workspaces} outside the two workspaces, "
                f"{self.giver_unreachable} out of the giver's reach, {self.receiver_unreachable} out of the "
                f"receiver's, {self.giver_collides} giver collisions, {self.receiver_collides} receiver "
                f"collisions, {self.agents_collide} giver-receiver collisions, {self.unchecked} unchecked, "
                f"{self.valid} valid, {self.from_roadmap} from the roadmap")


@dataclass
class Exchange:
    configurations: list          # ExchangeConfiguration, best (lowest cost) first
    counts: ExchangeCounts


def bounding_spheres(shapes) -> np.ndarray:
    """(k, 4) centre (shape frame) and radius of each coal shape's bounding sphere."""
    for g in shapes:
        g.computeLocalAABB()
    return np.array([np.append(np.asarray(g.aabb_center), g.aabb_radius) for g in shapes])


def overlap(a, b) -> bool:
    """a, b: (coal shapes, their bounding_spheres, (k, 4, 4) world poses): does any pair collide?
    The pairs whose bounding spheres meet (numpy) are checked with coal."""
    (ga, sa, pa), (gb, sb, pb) = a, b
    ca = np.einsum("kij,kj->ki", pa[:, :3, :3], sa[:, :3]) + pa[:, :3, 3]
    cb = np.einsum("kij,kj->ki", pb[:, :3, :3], sb[:, :3]) + pb[:, :3, 3]
    near = np.linalg.norm(ca[:, None] - cb[None], axis=-1) <= sa[:, None, 3] + sb[None, :, 3]
    req = coal.CollisionRequest()
    for i, k in zip(*np.nonzero(near)):
        res = coal.CollisionResult()
        if coal.collide(ga[i], coal.Transform3s(pa[i, :3, :3].copy(), pa[i, :3, 3].copy()),
                        gb[k], coal.Transform3s(pb[k, :3, :3].copy(), pb[k, :3, 3].copy()), req, res):
            return True
    return False


class Checker:
    """The coal checks of one scene: each robot with the object attached at its grasp (Scene: the
    world, itself, the object but its own hand; the human's body is an obstacle of the giver), then
    the giver against the receiver robot, or the human's hand and arm. The object counts as its
    convex hull."""

    def __init__(self, mesh, giver: Side, receiver: Side, obstacles=()):
        hull = mesh.convex_hull      # the held object's volume (conservative; fast against links)

        def held(side):
            return ("object", hull.vertices, hull.faces, np.linalg.inv(side.grasp))
        extra = receiver.agent.obstacles() if receiver.human else []
        self.scenes = [Scene(giver.agent, list(obstacles) + extra, attached=held(giver)),
                       None if receiver.human else Scene(receiver.agent, list(obstacles), attached=held(receiver))]
        self.data = [s and s.data() for s in self.scenes]
        self.bare = [Scene(giver.agent, list(obstacles) + extra),        # the robots without the object
                     None if receiver.human else Scene(receiver.agent, list(obstacles))]   # (the lines)
        self.bare_data = [s and s.data() for s in self.bare]
        self.human = receiver.agent if receiver.human else None
        self.human_values = receiver.fingers if receiver.human else None   # the hand's, at its grasp
        self.robots = []
        for scene in filter(None, self.scenes):
            shapes = [g.geometry for g in scene.robot.geom.geometryObjects]
            self.robots.append((shapes, bounding_spheres(shapes)))

    def _placed(self, k, data=None):
        """The robot's own geometries (not the held object) as placed by the last check."""
        shapes, spheres = self.robots[k]
        data = data or self.data[k]
        return shapes, spheres, np.array([data[1].oMg[i].homogeneous for i in range(len(shapes))])

    def refusal(self, q_giver, q_receiver, receiver_hand) -> str | None:
        """The name of the ExchangeCounts filter refusing the configuration, or None if it is free."""
        if self.scenes[0].collisions(q_giver, self.data[0]):
            return "giver_collides"
        if self.human is None and self.scenes[1].collisions(q_receiver, self.data[1]):
            return "receiver_collides"
        if self.human:
            _, shapes, poses = zip(*self.human.hand(receiver_hand, self.human_values))
            other = shapes, bounding_spheres(shapes), np.array(poses)
        else:
            other = self._placed(1)
        if overlap(self._placed(0), other):
            return "agents_collide"
        why = None if self.human else self._line_refusal(1, q_receiver, self._placed(0))
        return why or self._line_refusal(0, q_giver, other) or self._lift_refusal(q_giver)

    def _lift_refusal(self, q) -> str | None:
        """The giver's transfer comes down LIFT m onto the exchange configuration (motions.ends, holding
        the object): that line within reach and free of the world and itself, with the object."""
        line = line_from(self.scenes[0].robot, q, np.array([0.0, 0.0, LIFT]))
        if line is None:
            return "giver_unreachable"
        return "giver_collides" if any(self.scenes[0].collisions(p, self.data[0]) for p in line[1:]) else None

    def _line_refusal(self, k, q, other) -> str | None:
        """The straight motion of robot k (0 the giver: its retreat, opened; 1 the receiver: its approach,
        pre-shaped, from the pre-grasp with the hand opened) from q, APPROACH m back along its tool's Z:
        within reach, free of the world and itself, and of the other agent's geometries `other` (as
        `overlap` takes them) standing at the exchange."""
        robot, who = self.bare[k].robot, ("giver", "receiver")[k]
        f, q = robot.finger_idx, np.array(q, float)
        q[f] = opened(robot, q)[f] if k == 0 else preshape(robot, q[f])
        line = line_from(robot, q, -APPROACH * robot.frame_pose(q, "tool")[:3, 2])
        if line is None:
            return f"{who}_unreachable"
        line = list(line)                   # from q itself: the hand pre-shaped or opened there
        if k == 1:
            line[-1] = line[-1].copy()
            line[-1][f] = opened(robot, line[-1])[f]
        for p in line:
            if self.bare[k].collisions(p, self.bare_data[k]):
                return f"{who}_collides"
            if overlap(self._placed(k, self.bare_data[k]), other):
                return "agents_collide"
        return None


def scene_key(mesh, giver: Side, receiver: Side, obstacles) -> str:
    """What the valid set depends on: the object, both agents and grasps, the obstacles."""
    h = hashlib.sha1()
    for a in (mesh.vertices, mesh.faces):
        h.update(np.ascontiguousarray(a).tobytes())
    for side in (giver, receiver):
        h.update(repr(side.agent.pose if side.human else side.agent.end_effector).encode())
        h.update(side.grasp.tobytes() + (b"" if side.fingers is None else side.fingers.tobytes()))
    for name, v, _, pose in obstacles:
        h.update(name.encode() + np.asarray(pose, float).tobytes())
        h.update(np.ascontiguousarray(v, float).tobytes() if isinstance(v, np.ndarray) else b"")
    return h.hexdigest()


@dataclass
class ExchangeRoadmap:
    """Fig. 2.8: per scene key, the coal checker and the valid exchange configurations found so far
    (world coordinates), reused by the next request in that scene (the oldest scene goes first)."""
    scenes: int = 8
    entries: dict = field(default_factory=dict)

    def entry(self, key, build):
        if key not in self.entries:
            if len(self.entries) >= self.scenes:
                self.entries.pop(next(iter(self.entries)))
            self.entries[key] = (build(), [])
        return self.entries[key]


def _score(configs, giver: Side, receiver: Side) -> None:
    """Travel from the current bases and cost (travel less weighted manipulability), in place."""
    if not configs:
        return
    travel = np.zeros((len(configs), 2))
    travel[:, 0] = travel_time(giver.base, np.array([c.giver[giver.agent.base_idx] for c in configs]))
    if not receiver.human:
        travel[:, 1] = travel_time(receiver.base, np.array([c.receiver[receiver.agent.base_idx] for c in configs]))
    for c, t in zip(configs, travel):
        c.travel = t
        c.cost = float(t.sum() - MANIPULABILITY_WEIGHT * np.nanmin(c.manipulability) / W_REF)


def _within(c, giver: Side, receiver: Side, radius: float) -> bool:
    near = [np.hypot(*(c.giver[giver.agent.base_idx][:2] - giver.base[:2]))]
    if not receiver.human:
        near.append(np.hypot(*(c.receiver[receiver.agent.base_idx][:2] - receiver.base[:2])))
    return max(near) <= radius + 1e-9


def _round(sides, checker, radius, rng, n, counts, wanted):
    """One batch of Alg. 6: sample, close both chains, rank, check until `wanted` are valid."""
    giver, receiver = sides
    bases = [sample_bases(giver, receiver.base[:2], radius, rng, n), sample_bases(receiver, giver.base[:2], radius, rng, n)]
    poses, ok = sample_object_poses(sides, bases, rng)
    counts.sampled += n
    counts.outside_workspaces += int((~ok).sum())
    poses, bases = poses[ok], [b[ok] for b in bases]
    q_g, ok_g = close_chain(giver, bases[0], poses @ giver.grasp)
    counts.giver_unreachable += int((~ok_g).sum())
    poses, bases, q_g = poses[ok_g], [b[ok_g] for b in bases], q_g[ok_g]
    hands = poses @ receiver.grasp
    q_r, ok_r = close_chain(receiver, bases[1], hands)
    counts.receiver_unreachable += int((~ok_r).sum())
    idx = np.flatnonzero(ok_r)
    w = np.full((len(idx), 2), np.nan)
    w[:, 0] = manipulability(q_g[idx][:, giver.agent.arm_idx])
    if not receiver.human:
        w[:, 1] = manipulability(q_r[idx][:, receiver.agent.arm_idx])
    configs = [ExchangeConfiguration(poses[k], q_g[k], None if q_r is None else q_r[k], hands[k], None, w[j])
               for j, k in enumerate(idx)]
    _score(configs, giver, receiver)
    valid = []
    for j, c in enumerate(sorted(configs, key=lambda c: c.cost)):
        if len(valid) >= wanted:
            counts.unchecked += len(configs) - j
            break
        why = checker.refusal(c.giver, c.receiver, c.receiver_hand)
        if why:
            setattr(counts, why, getattr(counts, why) + 1)
        else:
            valid.append(c)
    return valid


def exchange_configurations(mesh, giver: Side, receiver: Side, obstacles=(), *, radius: float = 1.0,
                            keep: int = 10, seed: int = 0, roadmap: ExchangeRoadmap | None = None,
                            batch: int = BATCH, rounds: int = ROUNDS) -> Exchange:
    """Alg. 6 for the giver robot, the object (trimesh, object frame) and the receiver robot or human:
    up to `keep` collision-free exchange configurations, best first, with both bases within `radius`
    of their current poses; `obstacles`: (name, vertices, faces, 4x4 pose) as imap_robots.scene.
    Configurations valid in the roadmap for this scene are used first; new ones are added to it."""
    start = time.perf_counter()
    if giver.human:
        raise ValueError("the giver must be a robot")
    if not (np.isfinite(radius) and radius >= 0 and keep >= 1):
        raise ValueError("radius must be >= 0 and keep >= 1")
    counts = ExchangeCounts()
    obstacles = list(obstacles)

    def build():
        return Checker(mesh, giver, receiver, obstacles)
    checker, nodes = roadmap.entry(scene_key(mesh, giver, receiver, obstacles), build) if roadmap else (build(), [])
    found = [c for c in nodes if _within(c, giver, receiver, radius)]
    _score(found, giver, receiver)
    counts.from_roadmap = len(found)
    rng = np.random.default_rng(seed)
    for _ in range(rounds):
        if len(found) >= keep:
            break
        new = _round((giver, receiver), checker, radius, rng, batch, counts, keep - len(found))
        nodes.extend(new)
        found.extend(new)
    found.sort(key=lambda c: c.cost)
    counts.valid = len(found) - counts.from_roadmap
    counts.seconds = time.perf_counter() - start
    return Exchange(found[:keep], counts)
