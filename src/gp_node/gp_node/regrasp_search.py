"""RG_op's search of the manipulation graph (thesis 2.1.7; chapter 1 after Alami 89 and Koga 94).

`search` is A* on (transfers, object path length) compared lexicographically -- the fewest
re-placements first, then the shortest way for the object -- with a consistent heuristic: until at
a goal, one more transfer (two after a regrasp to a grasp that no goal placement takes, or at a
placement where none of those passes the cheap hand test) and the straight distance to the
nearest goal. The graph is lazy: the search asks `valid(i, j)` of a node when it pops it, and only
once (gp_node.regrasp's Graph validates it and keeps the verdict).
"""
from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass, field

import numpy as np

DIGITS = 9      # object path lengths rounded to a nanometre: two placements a float rounding apart
                # (a pose read back from a poster) keep their tie, broken by the search's own order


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
    dist, h_len = np.round(dist, DIGITS), np.round(h_len, DIGITS)   # ties stay ties under float rounding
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
