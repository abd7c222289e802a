"""RG_op: regrasping through the manipulation graph (thesis 2.1.7, Table 2.1; chapter 1 after
Alami 89 and Koga 94).

The discrete case of Alami 89: a finite set of grasps -- SG_op's set, in the object frame, so that
one grasp can be tried in every placement -- and a finite set of placements: SP_op's stable resting
faces at a few yaws on sites of the supports (where the object is, at the goal, at the centre of
every other support), plus the start and the goal. A node is a pair (placement, grasp) of
Grasp ∩ Placement: the hand clear of the obstacles (the planner's vectorised hand test) and a
collision-free whole-robot configuration holding the object there (CT_op's placing_configuration)
that also grasps it at rest. A transfer edge keeps the grasp and changes the placement (the robot
carries the object); a regrasp edge keeps the placement and changes the grasp (the robot lets go and
grasps it again). A path's steps are its transfers, each a (grasp, placement).

`search` is A* on (transfers, object path length) compared lexicographically -- the fewest
re-placements first, then the shortest way for the object -- with a consistent heuristic: until at
a goal, one more transfer (two after a regrasp to a grasp that no goal placement takes, or at a
placement where none of those passes the cheap hand test) and the straight distance to the
nearest goal. The graph is lazy: a
node is validated when the search pops it, and only once (`Graph` keeps every verdict, and `Graphs`
keeps the graph of an object in a scene for the next requests, as world.Planners keeps the PRM
roadmaps). Transit and transfer paths between the steps' configurations are PP_op's, planned when
the steps are executed.
"""
from __future__ import annotations

import copy
import hashlib
import heapq
import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from imap_robots import collision
from imap_robots.scene import Scene

from . import placements as sp
from .compatibility import RELEASE_HEIGHT, placing_configuration
from .hand_obstacles import COLLIDES
from .planner import Grasp, plan as plan_grasps
from .reach import HandChecker, finger_joints

SET_SIZE = 24              # grasps asked of SG_op
YAWS = (0.0, np.pi / 2, np.pi, -np.pi / 2)   # of every resting face at a site
BUDGET = 30.0              # s


class NoRegrasp(Exception):
    name = "gp::no_regrasp"

    def __init__(self, detail: str, counts: "Counts"):
        super().__init__(detail)
        self.detail, self.counts = detail, counts


@dataclass(frozen=True)
class Place:
    pose: np.ndarray       # 4x4 object frame in the world
    support: str

    @property
    def key(self) -> bytes:
        return np.round(self.pose, 4).tobytes()


@dataclass
class Node:
    release: np.ndarray    # holds the object RELEASE_HEIGHT above the placement (CT_op)
    grasp: np.ndarray      # the same base, the object grasped at rest there


@dataclass
class Step:
    grasp: Grasp           # world frame at the pick, its configuration grasping the object there
    place: Place           # where the object is put down
    release: np.ndarray    # configuration letting it go there


@dataclass
class Counts:
    placements: int = 0
    grasps: int = 0
    explored: int = 0      # nodes whose validity the search asked for
    valid: int = 0
    checked: int = 0       # of those, checked in this request (the others: the graph's memory)
    edges: int = 0
    seconds: float = 0.0

    def summary(self) -> str:
        return (f"{self.explored} nodes explored of {self.placements} placements x {self.grasps} grasps "
                f"({self.valid} valid, {self.checked} checked now), {self.edges} edges")


@dataclass
class Found:
    path: list | None      # nodes (placement index, grasp index) from the start to a goal
    reason: str = ""
    counts: Counts = field(default_factory=Counts)


def search(poses: np.ndarray, goal: np.ndarray, grasps: int, valid, radius: float = 0.0,
           deadline: float = np.inf, clear=None) -> Found:
    """A* over the nodes (i, j): placement poses[i] (poses[0] the start), grasp j < `grasps`;
    `goal` (P,) marks the goal placements, valid(i, j) says whether the node is in the graph, and
    clear(i) -> (grasps,) bool, if given, a cheap necessary condition of it. The object path
    length of a transfer is its displacement plus `radius` x its rotation angle."""
    P = len(poses)
    t, R = poses[:, :3, 3], poses[:, :3, :3]
    cos = (np.einsum("aij,bij->ab", R, R) - 1) / 2
    dist = np.linalg.norm(t[:, None] - t[None], axis=2) + radius * np.arccos(np.clip(cos, -1, 1))
    goals = np.flatnonzero(goal)
    h_len = np.linalg.norm(t[:, None] - t[goals][None], axis=2).min(1) * ~goal
    counts = Counts(placements=P, grasps=grasps)
    nodes = {}

    def check(i, j):
        if (i, j) not in nodes:
            nodes[i, j] = bool(valid(i, j))
            counts.explored += 1
            counts.valid += nodes[i, j]
        return nodes[i, j]

    # the two ends first: without a node at the start or at a goal there is no path
    for where, ends in (("where it is", [0]), ("at the goal", goals)):
        if not any(check(i, j) for i in ends for j in range(grasps)):
            return Found(None, f"no grasp of the {grasps} holds the object {where}", counts)
    at_goal = {j for (i, j), ok in nodes.items() if ok and goal[i]}
    holds = {}                         # grasp -> valid at some goal (asked when a regrasp is tried)

    def at_a_goal(g):
        if g not in holds:
            holds[g] = g in at_goal or any(check(i, g) for i in goals)
        return holds[g]

    last_stop = {}                     # placement -> a grasp a goal takes passes clear() there

    def more_after_transfer(k):
        """Transfers still needed at least once at placement k: 0 at a goal, 1 if a grasp that a
        goal takes could hold it there, else 2."""
        if goal[k]:
            return 0
        if k not in last_stop:
            ok = np.ones(grasps, bool) if clear is None else clear(k)
            last_stop[k] = any(ok[g] and at_a_goal(g) for g in range(grasps))
        return 1 if last_stop[k] else 2
    tie = itertools.count()
    heap = [(1, h_len[0], j not in at_goal, -next(tie), 0, 0.0, 0, j, False, None) for j in range(grasps)]
    heapq.heapify(heap)
    done = {}
    while heap:
        if time.perf_counter() > deadline:
            return Found(None, "the time budget ran out", counts)
        f, fl, pref, _, moves, length, i, j, regrasped, parent = heapq.heappop(heap)
        state = (i, j, regrasped)
        if state in done:
            continue
        if i and not regrasped and f < moves + more_after_transfer(i):   # the heuristic, refined when popped
            heapq.heappush(heap, (moves + more_after_transfer(i), fl, pref, -next(tie), moves, length, i, j, False,
                                  parent))
            continue
        if not check(i, j):
            continue
        done[state] = parent
        if goal[i]:
            at_goal.add(j)
            if moves:
                return Found(_path(done, state), "", counts)
        children = [(k, j, False, moves + 1, length + dist[i, k]) for k in range(1, P) if k != i]
        if not regrasped and i and not goal[i]:   # regrasps: the grasps that hold it at a goal first
            children += [(i, g, True, moves, length) for g in range(grasps) if g != j and at_a_goal(g)]
            children += [(i, g, True, moves, length) for g in range(grasps) if g != j and not at_a_goal(g)]
        for k, g, rg, m, L in children:
            if nodes.get((k, g)) is False or (k, g, rg) in done:
                continue
            counts.edges += 1
            first = holds.get(g, g in at_goal)
            more = (1 + (not first)) if rg else (0 if goal[k] else 1)    # a regrasp to a grasp no goal takes: 2
            heapq.heappush(heap, (m + more, L + h_len[k], not first, -next(tie), m, L, k, g, rg, state))
    return Found(None, "the graph holds no path", counts)


def _path(done, state):
    out = []
    while state is not None:
        out.append(state[:2])
        state = done[state]
    return out[::-1]


def site_places(model, stable, support: str, top: float, polygon: np.ndarray, xy, yaws=YAWS) -> list[Place]:
    """The object's stable placements (SP_op's, `stable`) at `xy` on a support, each resting face
    at `yaws`, those whose footprint lies on the support's top."""
    out = []
    for p in stable:
        for yaw in yaws:
            pose = sp.placement_pose(model.mesh, p, top, xy, yaw)
            hull = model.mesh.convex_hull.vertices @ pose[:3, :3].T + pose[:3, 3]
            if sp.inside_polygon(hull[hull[:, 2] < top + 1e-4, :2], polygon):
                out.append(Place(pose, support))
    return out


def support_under(model, pose, tops: dict, tol: float = 0.01) -> str:
    """The support whose top the object at `pose` rests on ('' if none)."""
    v = model.mesh.vertices @ pose[:3, :3].T + pose[:3, 3]
    low, xy = v[:, 2].min(), v[:, :2].mean(0)
    for name, (top, polygon) in tops.items():
        if abs(low - top) < tol and sp.inside_polygon(xy[None], polygon):
            return name
    return ""


def spread(grasps: list[Grasp], n: int) -> list[Grasp]:
    """n grasps of a ranked set, taken in turn from each approach direction and closing axis (the
    planner's frames come axis by axis: a regrasp needs grasps from every side), best first."""
    keys = [tuple(np.round(g.frame[:3, 2], 1)) + tuple(np.round(np.abs(g.frame[:3, 0]), 1)) for g in grasps]
    groups = {}
    for g, k in zip(grasps, keys):
        groups.setdefault(k, []).append(g)
    turns = itertools.zip_longest(*groups.values())
    return [g for turn in turns for g in turn if g is not None][:n]


class Graph:
    """The manipulation graph of one object among fixed obstacles: SG_op's grasp set (object
    frame) and every node validated so far."""

    def __init__(self, robot, model, obstacles, seed: int = 0, set_size: int = SET_SIZE):
        """obstacles: [(name, vertices, faces, 4x4 pose)], the supports among them."""
        self.robot, self.model, self.seed = robot, model, seed
        found, _ = plan_grasps(robot, model, np.eye(4), free_hand=True, collect=10 * set_size, seed=seed)
        self.grasps = spread(found, set_size)
        self.stable = sp.stable_placements(model.mesh, model.inertia.center)   # SP_op's resting faces
        self.frames = np.array([g.frame for g in self.grasps]).reshape(-1, 4, 4)
        self.fingers = [finger_joints(robot, g.fingers) for g in self.grasps]
        self.hand = HandChecker(robot, [], obstacles)
        self.geoms = [(k, collision.solid(v, f), None, p) for k, v, f, p in obstacles]
        self.scene = Scene(robot, self.geoms)
        self.data = self.scene.data()
        self.held = {}                     # grasp -> (scene with the object attached there, data)
        self.clear = {}                    # place key -> (G,) the hand is not in an obstacle
        self.nodes = {}                    # (place key, grasp) -> Node | None
        self.start_base = None
        self.checked = 0

    def emptied(self) -> "Graph":
        """The same object, obstacles and grasp set, no node validated yet (benchmarks)."""
        other = copy.copy(self)
        other.held, other.clear, other.nodes, other.checked = {}, {}, {}, 0
        return other

    def node(self, place: Place, j: int) -> Node | None:
        key = (place.key, j)
        if key not in self.nodes:
            self.nodes[key] = self._check(place, j) if self.clear_at(place)[j] else None
        return self.nodes[key]

    def clear_at(self, place: Place) -> np.ndarray:
        if place.key not in self.clear:
            self.clear[place.key] = self._clear(place.pose)
        return self.clear[place.key]

    def _clear(self, pose: np.ndarray) -> np.ndarray:
        """(G,) per grasp, once per placement: the object there (RELEASE_HEIGHT above its rest, as
        CT_op holds it) is free of the obstacles (coal), and the hand at the grasp is not in one (the
        planner's vectorised test)."""
        import coal

        lifted = pose.copy()
        lifted[2, 3] += RELEASE_HEIGHT
        tf = collision.transform(lifted)
        if any(coal.collide(self.model.bvh, tf, g, collision.transform(p), coal.CollisionRequest(),
                            coal.CollisionResult()) for _, g, _, p in self.geoms):
            return np.zeros(len(self.grasps), bool)
        fingers = np.array([g.fingers for g in self.grasps])
        return self.hand.obstacle_states(pose @ self.frames, fingers) != COLLIDES

    def _check(self, place: Place, j: int) -> Node | None:
        """CT_op at the placement, then the same base grasping the object at rest."""
        self.checked += 1
        r = self.robot
        if j not in self.held:
            scene = Scene(r, self.geoms, attached=("object", self.model.bvh, None, np.linalg.inv(self.frames[j])))
            self.held[j] = scene, scene.data()
        scene, data = self.held[j]
        q, _ = placing_configuration(r, scene, self.frames[j], place.pose, self.fingers[j], seed=self.seed,
                                     start_base=self.start_base)
        if q is None:
            return None
        pick = q.copy()
        pick[r.arm_idx] = r.arm_ik(place.pose @ self.frames[j], q[r.base_idx], q[r.arm_idx])[0]
        if np.isnan(pick).any() or not r.within_limits(pick)[0] or not self.scene.free(pick, self.data):
            return None
        return Node(q, pick)

    def grasp_at(self, j: int, pose: np.ndarray, q: np.ndarray) -> Grasp:
        """Grasp j of the set in the world with the object at `pose`, configuration q."""
        g, rot = self.grasps[j], pose[:3, :3]
        return Grasp(frame=pose @ g.frame, contacts=g.contacts @ rot.T + pose[:3, 3], normals=g.normals @ rot.T,
                     faces=g.faces, fingers=g.fingers, quality=g.quality, quality_l1=g.quality_l1,
                     penalty=g.penalty, quality_linf=g.quality_linf, configuration=q)


class Graphs:
    """The manipulation graphs per (robot, object, obstacles, seed); a few are kept."""

    def __init__(self, keep: int = 4):
        self.cache, self.keep = {}, keep

    def get(self, robot, model, obstacles, seed: int = 0) -> Graph:
        h = hashlib.sha1(robot.end_effector.encode() + np.int64(seed).tobytes())
        for arr in (model.mesh.vertices, model.mesh.faces):
            h.update(np.ascontiguousarray(arr).tobytes())
        for name, v, f, pose in sorted(obstacles, key=lambda o: o[0]):
            h.update(name.encode() + np.ascontiguousarray(pose, float).tobytes() + np.ascontiguousarray(v, float).tobytes())
        key = h.hexdigest()
        if key not in self.cache:
            if len(self.cache) >= self.keep:
                self.cache.pop(next(iter(self.cache)))
            self.cache[key] = Graph(robot, model, obstacles, seed)
        return self.cache[key]


def plan(graph: Graph, start: np.ndarray, supports: dict, target: np.ndarray | None = None,
         support: str = "", near=None, time_budget: float = BUDGET, start_base=None) -> tuple[list[Step], Counts]:
    """RG_op: the steps taking the object from `start` (4x4) to the goal -- the `target` pose, or a
    stable placement on `support` at `near` (x, y; None: the support's centre) -- or NoRegrasp.
    supports: {name: world vertices} of the support surfaces."""
    t0 = time.perf_counter()
    model = graph.model
    tops = {k: sp.support_top(v) for k, v in supports.items()}
    if target is not None:
        goals = [Place(np.asarray(target, float), support or support_under(model, target, tops))]
        if not goals[0].support:
            raise ValueError("the target pose does not rest on a support surface")
    else:
        top, polygon = tops[support]
        goals = site_places(model, graph.stable, support, top, polygon, polygon.mean(0) if near is None else near)
    if not goals:
        raise NoRegrasp(f"no stable placement of the object fits on {support} there", Counts(grasps=len(graph.grasps)))
    here = Place(np.asarray(start, float), support_under(model, start, tops))
    # intermediate sites: where the object is, at the goal, the centre of every other support
    sites = {p.support: (p.pose @ np.append(model.mesh.center_mass, 1))[:2] for p in (goals[0], here)}
    others = [p for k, (top, polygon) in tops.items()
              for p in site_places(model, graph.stable, k, top, polygon, sites.get(k, polygon.mean(0)))]
    seen = {p.key for p in goals} | {here.key}
    others = [p for p in others if not (p.key in seen or seen.add(p.key))]
    places = [here, *goals, *others]
    goal = np.zeros(len(places), bool)
    goal[1:1 + len(goals)] = True
    graph.start_base = start_base
    checked = graph.checked
    found = search(np.array([p.pose for p in places]), goal, len(graph.grasps),
                   lambda i, j: graph.node(places[i], j) is not None, model.inertia.radius,
                   t0 + (time_budget or BUDGET), lambda i: graph.clear_at(places[i]))
    counts = found.counts
    counts.checked, counts.seconds = graph.checked - checked, time.perf_counter() - t0
    if found.path is None:
        raise NoRegrasp(f"{found.reason}: {counts.summary()}", counts)
    steps = []
    for (i, j), (k, g) in zip(found.path[:-1], found.path[1:]):
        if k != i:      # a transfer: pick at placement i with grasp j, put down at k
            pick = graph.node(places[i], j).grasp
            steps.append(Step(graph.grasp_at(j, places[i].pose, pick), places[k], graph.node(places[k], j).release))
    return steps, counts

