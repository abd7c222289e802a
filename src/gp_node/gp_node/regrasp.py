"""RG_op: regrasping through the manipulation graph (thesis 2.1.7, Table 2.1; chapter 1 after
Alami 89 and Koga 94).

The discrete case of Alami 89: a finite set of grasps -- SG_op's set, in the object frame, so that
one grasp can be tried in every placement -- and a finite set of placements: SP_op's stable resting
faces at a few yaws on sites of the supports (where the object is, at the goal, at the centre of
every other support), plus the start and the goal. A node is a pair (placement, grasp) of
Grasp ∩ Placement: the hand clear of the obstacles at the grasp and, pre-shaped, along its approach
line (the planner's vectorised hand test, approach_line) and a
collision-free whole-robot configuration holding the object there (CT_op's placing_configuration)
that also grasps it at rest, the whole robot free along PP_op's straight approach to that
grasp. A transfer edge keeps the grasp and changes the placement (the robot
carries the object); a regrasp edge keeps the placement and changes the grasp (the robot lets go and
grasps it again). A path's steps are its transfers, each a (grasp, placement).

The search (regrasp_search: A* on the fewest re-placements, then the object's path length) is
lazy: a node is validated when the search pops it, and only once (`Graph` keeps every verdict, and
`Graphs` keeps the graph of an object in a scene for the next requests, keyed by ObjMod's (id,
revision) of the object and the obstacles' revisions and poses, as world.Planners keeps the PRM
roadmaps). Transit and transfer paths between the steps' configurations are PP_op's, planned when
the steps are executed.
"""
from __future__ import annotations

import copy
import itertools
import time
from dataclasses import dataclass

import numpy as np

from imap_robots import collision
from imap_robots.scene import Scene

from . import approach_line, motions, placements as sp
from .compatibility import RELEASE_HEIGHT, placing_configuration
from .hand_obstacles import COLLIDES, UNKNOWN
from .planner import Grasp, plan as plan_grasps
from .reach import HandChecker, finger_joints
from .regrasp_search import Counts, Found, search   # noqa: F401 (RG_op's search, here for its callers)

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


def spread(grasps: list[Grasp], n: int, axes: np.ndarray) -> list[Grasp]:
    """n grasps of a ranked set, taken in turn from each side: the approach's nearest principal
    axis direction (of `axes`, 3 x 3 columns) and the closing axis' nearest principal axis, best
    first (a regrasp needs grasps from every side; tilts and spins of one side are one side)."""
    groups = {}
    for g in grasps:
        z, x = axes.T @ g.frame[:3, 2], np.abs(axes.T @ g.frame[:3, 0])
        k = int(np.argmax(np.abs(z)))
        groups.setdefault((k, bool(z[k] > 0), int(np.argmax(x))), []).append(g)
    turns = itertools.zip_longest(*groups.values())
    return [g for turn in turns for g in turn if g is not None][:n]


class Graph:
    """The manipulation graph of one object among fixed obstacles: SG_op's grasp set (object
    frame) and every node validated so far."""

    def __init__(self, robot, model, obstacles, seed: int = 0, set_size: int = SET_SIZE):
        """obstacles: [(name, vertices, faces, 4x4 pose)], the supports among them."""
        self.robot, self.model, self.seed = robot, model, seed
        found, _ = plan_grasps(robot, model, np.eye(4), free_hand=True, way_in=approach_line.SAMPLES,
                               collect=10 * set_size, seed=seed)
        self.grasps = spread(found, set_size, model.inertia.axes)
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
        CT_op holds it) is free of the obstacles (coal), the hand at the grasp is not in one (the
        planner's vectorised test), nor the pre-shaped hand along its approach line (approach_line:
        the planes, then coal where they leave it undecided; the object itself: SG_op's way_in)."""
        lifted = pose.copy()
        lifted[2, 3] += RELEASE_HEIGHT
        others = [(g, collision.transform(p)) for _, g, _, p in self.geoms]
        if collision.collides_any(self.model.bvh, collision.transform(lifted), others):
            return np.zeros(len(self.grasps), bool)
        fingers = np.array([g.fingers for g in self.grasps])
        frames = pose @ self.frames
        lines = approach_line.line_states(self.hand, frames, fingers)
        ok = (self.hand.obstacle_states(frames, fingers) != COLLIDES) & (lines != COLLIDES)
        for j in np.flatnonzero(ok & (lines == UNKNOWN)):
            ok[j] = approach_line.line_free(self.hand, frames[j], fingers[j], others)
        return ok

    def _check(self, place: Place, j: int) -> Node | None:
        """CT_op at the placement, then the same base grasping the object at rest."""
        self.checked += 1
        r = self.robot
        if j not in self.held:
            scene = Scene(r, self.geoms, attached=("object", self.model.bvh, None, np.linalg.inv(self.frames[j])))
            self.held[j] = scene, scene.data()
        scene, data = self.held[j]
        q, _ = placing_configuration(r, scene, self.frames[j], place.pose, self.fingers[j], seed=self.seed,
                                     start_base=self.start_base, depart=motions.DEPART)
        if q is None:
            return None
        pick = q.copy()
        pick[r.arm_idx] = r.arm_ik(place.pose @ self.frames[j], q[r.base_idx], q[r.arm_idx])[0]
        if np.isnan(pick).any() or not r.within_limits(pick)[0] or not self.scene.free(pick, self.data):
            return None
        return Node(q, pick) if self._approach_free(pick) else None

    def _approach_free(self, pick: np.ndarray) -> bool:
        """The whole robot along PP_op's straight approach to `pick` (motions.approach_ends: the
        fingers pre-shaped, the tool APPROACH m back along its Z) is free of the obstacles and of
        itself (the hand alone was checked on its line by _clear; the arm's IK along it may not be)."""
        goal = pick.copy()
        goal[self.robot.finger_idx] = motions.preshape(self.robot, pick[self.robot.finger_idx])
        line = motions.approach_ends(self.robot, goal, goal, motions.APPROACH)
        return line[0] is not None and all(self.scene.free(p, self.data) for p in line)

    def grasp_at(self, j: int, pose: np.ndarray, q: np.ndarray) -> Grasp:
        """Grasp j of the set in the world with the object at `pose`, configuration q."""
        g, rot = self.grasps[j], pose[:3, :3]
        return Grasp(frame=pose @ g.frame, contacts=g.contacts @ rot.T + pose[:3, 3], normals=g.normals @ rot.T,
                     faces=g.faces, fingers=g.fingers, quality=g.quality, quality_l1=g.quality_l1,
                     penalty=g.penalty, quality_linf=g.quality_linf, quality_robust=g.quality_robust,
                     quality_hold=g.quality_hold, configuration=q)


class Graphs:
    """The manipulation graphs per (end effector, seed, object, world); a few are kept. The object is
    its key in gP's world model (world.WorldObject.key: ObjMod's (id, revision)); the world, its
    obstacles' keys and poses: nothing of a mesh is hashed per request."""

    def __init__(self, keep: int = 4):
        self.cache, self.keep = {}, keep
        self.builds = 0

    def get(self, robot, model, held, obstacles: dict, seed: int = 0) -> Graph:
        """The graph of `model` (the planning model of `held`, a world.WorldObject) among `obstacles`
        {id: WorldObject}."""
        key = (robot.end_effector, seed, held.key,
               tuple((k, o.key, np.round(o.pose, 9).tobytes()) for k, o in sorted(obstacles.items())))
        if key not in self.cache:
            if len(self.cache) >= self.keep:
                self.cache.pop(next(iter(self.cache)))
            self.cache[key] = Graph(robot, model, [o.obstacle() for o in obstacles.values()], seed)
            self.builds += 1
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

