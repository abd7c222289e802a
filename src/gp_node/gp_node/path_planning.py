"""PP_op: collision-free paths of the whole robot between two configurations (thesis 2.1.6, 5.3.4).

Sampling-based planning with OMPL: RRTConnect (bidirectional RRT) by default, or PRM whose
roadmap is learnt per scene and reused by later queries (roadmap.py; the thesis' PRM / visibility
PRM: OMPL 2's Python bindings have no SPARS).

OMPL's state space is the arm's 6 joints (the base stays where it is: short motions near a
table) or the base pose plus the arm (9 dimensions); a custom motion validator checks every edge
as the motion the robot executes (validity.py: base turn-drive-turn, then the arm in joint
space), so the path OMPL returns, its shortcuts included, is what is executed. Fingers keep their
start values. RRTConnect checks at RESOLUTION and its path is re-checked at DENSE_RESOLUTION; PRM
checks its roadmap, its queries and its shortcuts at DENSE_RESOLUTION. plan_with_ends adds the
straight end segments (motions.py) around the planned middle.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from imap_core.errors import NamedError
from imap_robots.base import wrap

from .roadmap import Roadmap
from .validity import DENSE_RESOLUTION, RESOLUTION, Checker, edge

PLANNERS = ("rrt_connect", "prm")
PRM_LEARN = 1.0          # s a PRM query may spend learning before RRTConnect answers it
PRM_NEIGHBOURS = 5       # roadmap connections tried per new milestone (OMPL's default: 10)
BASE_STILL = (1e-3, 1e-3)   # m, rad: a goal base this close to the start's is not a base motion
ou.setLogLevel(ou.LOG_WARN)
# OMPL 2 seeds its random generators once per process (it refuses a new seed once any exists):
# a fresh process replays the same plans for the same sequence of requests.
ou.RNG.setSeed(1)


class PathError(NamedError):
    pass


@dataclass
class PathResult:
    path: np.ndarray         # (K, nq) configurations, start first, goal last
    planner: str
    seconds: float
    resolution: float
    base_moves: bool

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.path, axis=0), axis=1).sum())


class _Space:
    """The OMPL space of a query: the arm's joints (base fixed) or base pose + arm joints."""

    def __init__(self, robot, start, goal, move_base: bool, base_bounds):
        self.robot, self.start = robot, np.asarray(start, float)
        self.dims = np.concatenate([robot.base_idx, robot.arm_idx]) if move_base else robot.arm_idx
        lo, hi = robot.lower[self.dims].copy(), robot.upper[self.dims].copy()
        if move_base:
            (lo[0], lo[1]), (hi[0], hi[1]) = base_bounds
            lo[2], hi[2] = -np.pi, np.pi
        self.space = ob.RealVectorStateSpace(len(self.dims))
        bounds = ob.RealVectorBounds(len(self.dims))
        for i, (a, b) in enumerate(zip(lo, hi)):
            bounds.setLow(i, float(a))
            bounds.setHigh(i, float(b))
        self.space.setBounds(bounds)
        self.heading = 2 if move_base else None

    def q(self, state) -> np.ndarray:
        return self.q_of([state[i] for i in range(len(self.dims))])

    def q_of(self, vector) -> np.ndarray:
        """The configuration of a point of the space (the other joints as at the start)."""
        q = self.start.copy()
        q[self.dims] = vector
        return q

    def vector(self, q) -> np.ndarray:
        """The point of the space of configuration q (heading wrapped into the bounds)."""
        v = np.asarray(q, float)[self.dims].copy()
        if self.heading is not None:
            v[self.heading] = float(wrap(v[self.heading]))
        return v

    def state(self, q):
        s = self.space.allocState()
        for i, x in enumerate(self.vector(q)):
            s[i] = float(x)
        return s


class PathPlanner:
    """Plans in one scene; keeps the PRM roadmaps of that scene for later queries."""

    def __init__(self, robot, scene, base_bounds=((-5.0, -5.0), (5.0, 5.0))):
        self.robot, self.checker = robot, Checker(robot, scene)
        self.base_bounds = base_bounds
        self.roadmaps = {}       # (move_base, fixed part of the start) -> Roadmap
        self.timing = {}

    def _setup(self, space, step: float, both_ways: bool = False):
        si = ob.SpaceInformation(space.space)
        si.setStateValidityChecker(lambda s: bool(self.checker.free(space.q(s))))
        checker = self.checker

        class Motion(ob.MotionValidator):
            """Edges are directed (the base moves with the arm as it was): RRTConnect and the
            simplifier check them in the direction they are travelled; a roadmap needs both."""

            def checkMotion(self, s1, s2, *last_valid):
                return bool(checker.motion_free(space.q(s1), space.q(s2), step, both_ways))

        motion = Motion(si)
        si.setMotionValidator(motion)
        si.setStateValidityCheckingResolution(0.01)
        si.setup()
        return si, motion

    def plan(self, start, goal, planner: str = "rrt_connect", time_budget: float = 5.0,
             seed: int = 0) -> PathResult:
        """RRTConnect plans at RESOLUTION and its path is re-checked at DENSE_RESOLUTION (planned
        again at it if that fails). PRM's roadmap, queries and shortcuts are checked at
        DENSE_RESOLUTION; a query whose ends the roadmap does not connect after PRM_LEARN s of
        learning is planned by RRTConnect (the result names the planner that answered)."""
        t0 = time.perf_counter()
        robot = self.robot
        start, goal = np.asarray(start, float), np.asarray(goal, float).copy()
        goal[robot.finger_idx] = start[robot.finger_idx]
        if planner not in PLANNERS:
            raise PathError("gp::unknown_planner", f"{planner!r} (one of {', '.join(PLANNERS)})")
        for name, q in (("start", start), ("goal", goal)):
            if not self.checker.free(q):
                raise PathError(f"gp::{name}_in_collision", "colliding: " + self.checker.colliding(q))
        db = np.abs(goal[robot.base_idx] - start[robot.base_idx])
        move_base = bool(db[:2].max() > BASE_STILL[0] or abs(wrap(db[2])) > BASE_STILL[1])
        bases = [False, True] if not move_base else [True]
        attempts = [("prm", b, DENSE_RESOLUTION) for b in bases] if planner == "prm" else []
        attempts += [("rrt_connect", b, RESOLUTION) for b in bases]
        attempts.append(("rrt_connect", True, DENSE_RESOLUTION))   # a collision between samples: finer
        error = None
        for k, (name, with_base, step) in enumerate(attempts):
            left = time_budget - (time.perf_counter() - t0)
            share = left if k == len(attempts) - 1 else left / 2
            try:
                if self.checker.motion_free(start, goal, step):
                    path = np.stack([start, goal])
                else:
                    path = self._solve(start, goal, with_base, name, step,
                                       min(share, PRM_LEARN) if name == "prm" else share)
            except PathError as e:
                error = e
                continue
            t1 = time.perf_counter()
            bad = self.checker.path_free(path) if step != DENSE_RESOLUTION else None
            self.timing["dense"] = time.perf_counter() - t1
            if bad is None:
                moves = bool(np.abs(np.diff(path[:, robot.base_idx], axis=0)).max() > 1e-9)
                return PathResult(path, name, time.perf_counter() - t0, DENSE_RESOLUTION, moves)
            error = PathError("gp::no_path", f"edge {bad[0]} collides at {DENSE_RESOLUTION} resolution "
                              f"({bad[1]}); planned at {step}")
        raise PathError("gp::no_path", f"{error.detail}; {time.perf_counter() - t0:.2f} s spent")

    def roadmap(self, start, move_base: bool) -> Roadmap:
        """The roadmap of this scene for motions of these joints (the others as in `start`)."""
        space = _Space(self.robot, start, start, move_base, self.base_bounds)
        key = (move_base, tuple(np.round(np.delete(np.asarray(start, float), space.dims), 6)))
        if key not in self.roadmaps:
            si, _ = self._setup(space, DENSE_RESOLUTION, both_ways=True)
            directed, _ = self._setup(space, DENSE_RESOLUTION)
            self.roadmaps[key] = Roadmap(space, si, directed, PRM_NEIGHBOURS,
                                         lambda qa, qb: self.checker.motion_free(qa, qb, DENSE_RESOLUTION))
        roadmap = self.roadmaps[key]
        roadmap.space.start = np.asarray(start, float)
        return roadmap

    def _solve(self, start, goal, move_base, planner, step, budget):
        t0 = time.perf_counter()
        if planner == "prm":
            roadmap = self.roadmap(start, move_base)
            space, si = roadmap.space, roadmap.directed
            configs = roadmap.query(start, goal, t0 + budget)
            solved = configs is not None
            solution = og.PathGeometric(si)
            for q in configs or ():
                solution.append(space.state(q))
            status = f"{roadmap.milestones()} milestones"
        else:
            space = _Space(self.robot, start, goal, move_base, self.base_bounds)
            si, _ = self._setup(space, step)
            pdef = ob.ProblemDefinition(si)
            pdef.setStartAndGoalStates(space.state(start), space.state(goal))
            algo = og.RRTConnect(si)
            algo.setProblemDefinition(pdef)
            algo.setup()
            status = algo.solve(max(0.01, budget))
            solved = pdef.hasExactSolution()
            solution = pdef.getSolutionPath() if solved else None
        self.timing["solve"] = time.perf_counter() - t0
        if not solved:
            raise PathError("gp::no_path", f"{planner} ({'base and arm' if move_base else 'arm only'}): "
                            f"no path in {time.perf_counter() - t0:.2f} s ({status})")
        simplify(si, solution)
        self.timing["simplify"] = time.perf_counter() - t0 - self.timing["solve"]
        path = np.stack([space.q(solution.getState(i)) for i in range(solution.getStateCount())])
        path[0], path[-1] = start, goal   # exact ends (headings unwrapped as given)
        return path


def simplify(si, path) -> None:
    """Shortcuts between vertices of `path` through si's motion validator (OMPL), in the direction
    of travel."""
    simplifier = og.PathSimplifier(si)
    simplifier.reduceVertices(path)
    simplifier.collapseCloseVertices(path)


def plan_with_ends(path_planner: PathPlanner, start, goal, start_ends=(), goal_ends=(), ends_checker=None,
                   **kw) -> PathResult:
    """A path start -> start_ends... ~> ...goal_ends -> goal: the end edges are short straight
    motions (a depart or lift; a finger pre-shape, an approach or a lowering) checked by
    `ends_checker` (e.g. without a held object that rests on its support there), the middle, from
    the last of start_ends to the first of goal_ends, is planned."""
    ends_checker = ends_checker or path_planner.checker
    first = [start, *start_ends]
    last = [*goal_ends, goal]
    for name, chain in (("start", first), ("goal", last)):
        if any(q is None for q in chain):
            raise PathError("gp::no_path", f"the straight motion at the {name} is out of reach")
        for qa, qb in zip(chain[:-1], chain[1:]):
            if not ends_checker.motion_free(qa, qb, DENSE_RESOLUTION):
                hit = next(q for q in edge(path_planner.robot, qa, qb, DENSE_RESOLUTION) if not ends_checker.free(q))
                raise PathError(f"gp::{name}_in_collision", f"the straight motion at the {name}: "
                                + ends_checker.colliding(hit))
    middle = path_planner.plan(first[-1], last[0], **kw)
    middle.path = np.concatenate([np.reshape(first[:-1], (-1, len(start))), middle.path,
                                  np.reshape(last[1:], (-1, len(start)))])
    return middle
