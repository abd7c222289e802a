"""The PRM of one scene for repeated queries (thesis 2.1.6 and 5.3.4: a roadmap of the
environment, computed once and reused by every query).

Learning is OMPL's PRM (`og.PRM.constructRoadmap`: valid samples, each connected to its nearest
milestones, roadmap expansion from poorly connected ones). Every roadmap edge is checked both ways
(an edge is a directed motion: imap_robots.base) at the dense resolution, so a path along the
roadmap needs no re-check.

The query is PRM's query phase (Kavraki et al. 1996), here on the learnt roadmap rather than by
`og.PRM.solve`, which grows the roadmap while it searches and keeps the query's start and goal as
milestones: the start is connected to the nearest milestone it reaches (nearest first, those of
the largest connected component first), the goal to the nearest one of the same component that
reaches it, and the roadmap is searched with Dijkstra (scipy). Only when an end does not connect
does the roadmap grow (OMPL, a slice at a time) and the query is tried again.
"""
from __future__ import annotations

import time

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, dijkstra
from scipy.spatial import cKDTree

CANDIDATES = 64     # nearest milestones tried per end of a query
GROW_SLICE = 0.25   # s of learning between two tries of a query that did not connect


class Roadmap:
    def __init__(self, space, si, directed, neighbours: int, motion_free):
        """space: the planner's _Space; si: its SpaceInformation for learning (motions checked
        both ways), directed: the same checking each motion one way (for shortcuts);
        motion_free(qa, qb): the directed motion qa -> qb is free."""
        self.space, self.si, self.directed, self.motion_free = space, si, directed, motion_free
        self.prm = og.PRM(si)
        self.prm.setMaxNearestNeighbors(neighbours)
        self.prm.setProblemDefinition(ob.ProblemDefinition(si))
        self.prm.setup()
        self._seen = -1                 # milestone count of the last copy of the graph
        self.learning_seconds = 0.0

    def learn(self, seconds: float) -> None:
        t = time.perf_counter()
        self.prm.constructRoadmap(ob.timedPlannerTerminationCondition(seconds))
        self.learning_seconds += time.perf_counter() - t

    def milestones(self) -> int:
        return self.prm.milestoneCount()

    def query(self, start, goal, deadline: float):
        """Configurations start, milestones..., goal (every motion between them free), or None
        when the roadmap does not connect them by `deadline` (perf_counter)."""
        while True:
            path = self._connect(np.asarray(start, float), np.asarray(goal, float))
            if path is not None or time.perf_counter() >= deadline:
                return path
            self.learn(min(GROW_SLICE, deadline - time.perf_counter()))

    def _sync(self) -> None:
        """A copy of OMPL's graph: milestones (M, d), edge lengths (CSR), components, k-d tree."""
        if self.prm.milestoneCount() == self._seen:
            return
        self._seen = self.prm.milestoneCount()
        data = ob.PlannerData(self.si)
        self.prm.getPlannerData(data)
        d = len(self.space.dims)
        m = data.numVertices()
        self.x = np.array([[s[i] for i in range(d)] for s in (data.getVertex(k).getState() for k in range(m))]
                          ).reshape(m, d)
        ends = [data.getEdges(k) for k in range(m)]
        rows = np.repeat(np.arange(m), [len(e) for e in ends])
        cols = np.fromiter((j for e in ends for j in e), dtype=np.int64, count=len(rows))
        lengths = np.linalg.norm(self.x[rows] - self.x[cols], axis=1)
        self.graph = csr_matrix((lengths, (rows, cols)), shape=(m, m))
        _, self.component = connected_components(self.graph, directed=False)
        self.size = np.bincount(self.component)
        self.tree = cKDTree(self.x) if m else None

    def _connect(self, start, goal):
        self._sync()
        if self.tree is None or len(self.x) == 0:
            return None
        space, k = self.space, min(CANDIDATES, len(self.x))
        near_start = np.atleast_1d(self.tree.query(space.vector(start), k)[1])
        near_start = near_start[np.argsort(-self.size[self.component[near_start]], kind="stable")]
        a = next((i for i in near_start if self.motion_free(start, space.q_of(self.x[i]))), None)
        if a is None:
            return None
        near_goal = np.atleast_1d(self.tree.query(space.vector(goal), k)[1])
        near_goal = near_goal[self.component[near_goal] == self.component[a]]
        b = next((i for i in near_goal if self.motion_free(space.q_of(self.x[i]), goal)), None)
        if b is None:
            return None
        _, before = dijkstra(self.graph, directed=False, indices=a, return_predecessors=True)
        chain = [b]
        while chain[-1] != a:
            chain.append(before[chain[-1]])
        return [start, *(space.q_of(self.x[i]) for i in reversed(chain)), goal]
