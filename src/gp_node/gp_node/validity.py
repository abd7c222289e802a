"""PP_op's validity checking (thesis 2.1.6): a motion between two configurations as the robot
executes it, and one scene's batched collision checks of it.

The motion (an edge) is the one xarm (`joint_space`) and qarm execute: the differential-drive base
turns, drives straight and turns with the arm as it was (it cannot slide sideways), then the arm
moves in joint space (imap_robots.base). Its configurations, RESOLUTION or DENSE_RESOLUTION apart,
are checked in one call of pinocchio's broadphase (coal collision of the geometry model of
imap_robots.scene: robot, obstacles, a held object) on THREADS threads, coarse to fine.
"""
from __future__ import annotations

import os
from functools import lru_cache

import numpy as np

from imap_robots.base import turn_drive_turn

RESOLUTION = 0.02        # rad (joints, heading) and m (base) between checked configurations
DENSE_RESOLUTION = 0.01
THREADS = min(2, os.cpu_count() or 1)   # collision checks of a motion share this many threads


def edge(robot, qa, qb, step: float = RESOLUTION) -> np.ndarray:
    """(K, nq) configurations along the motion qa -> qb, qa excluded, qb included: base legs
    (turn, drive, turn; arm as in qa), then the arm (and fingers) linearly in joint space."""
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    b = robot.base_idx
    out, q = [], qa
    if np.abs(qb[b] - qa[b]).max() > 1e-9:
        for pose in turn_drive_turn(qa[b], qb[b])[1:]:
            nxt = q.copy()
            nxt[b] = pose
            out.append(_line(q, nxt, step))
            q = nxt
    if np.abs(qb - q).max() > 1e-12:
        out.append(_line(q, qb, step))
    return np.concatenate(out) if out else qb[None].copy()


def _line(qa, qb, step):
    n = max(1, int(np.ceil(np.abs(qb - qa).max() / step)))
    s = np.arange(1, n + 1)[:, None] / n
    return qa + s * (qb - qa)


@lru_cache(maxsize=4096)
def _coarse_to_fine(n: int) -> np.ndarray:
    """0..n-1 coarse to fine: every 2^k-th (the largest k first), then every 2^(k-1)-th, ..."""
    order, seen = [], np.zeros(n, bool)
    stride = 1 << max(0, n.bit_length() - 1)
    while stride:
        for i in range(stride - 1, n, stride):
            if not seen[i]:
                seen[i] = True
                order.append(i)
        stride //= 2
    return np.array(order, dtype=np.int64)


class Checker:
    """State and motion validity of one scene, batched: the configurations of a motion are checked
    in one call of pinocchio's broadphase (coal's dynamic AABB tree), in C++."""

    def __init__(self, robot, scene, threads: int = THREADS):
        import pinocchio as pin

        self.robot, self.scene, self.threads = robot, scene, threads
        self.pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(robot.model, scene.geom, threads)
        self._check = pin.computeCollisionsInParallel
        self.data = scene.data()
        self.checks = 0

    def all_free(self, configs) -> bool:
        """Every configuration of (K, nq) `configs` is free (stops at the first collision)."""
        configs = np.asarray(configs, float)
        self.checks += len(configs)
        threads = self.threads if len(configs) > 16 else 1
        return not self._check(threads, self.pool, np.asfortranarray(configs.T), True, True).any()

    def free(self, q) -> bool:
        return self.all_free(np.asarray(q, float)[None])

    def motion_free(self, qa, qb, step: float = RESOLUTION, both_ways: bool = False) -> bool:
        """The motion qa -> qb (and qb -> qa) is free at `step`. Its configurations are checked
        coarse to fine (the same set, reordered): a colliding edge is refuted after a few."""
        confs = edge(self.robot, qa, qb, step)
        if both_ways:
            confs = np.concatenate([confs, edge(self.robot, qb, qa, step)])
        return self.all_free(confs[_coarse_to_fine(len(confs))])

    def path_free(self, path, step: float = DENSE_RESOLUTION):
        """None if every edge of the path is free at `step`, else (edge index, colliding pairs)."""
        for k, (qa, qb) in enumerate(zip(path[:-1], path[1:])):
            confs = edge(self.robot, qa, qb, step)
            if not self.all_free(confs):
                hit = next(q for q in confs if not self.free(q))
                return k, self.scene.collisions(hit, self.data, stop_at_first=False)
        return None

    def colliding(self, q) -> str:
        pairs = self.scene.collisions(q, self.data, stop_at_first=False)
        return ", ".join(f"{a} - {b}" for a, b in pairs) or "(within coal's tolerance of contact)"
