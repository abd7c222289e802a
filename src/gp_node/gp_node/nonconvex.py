"""The non-convex grasp planner (thesis 4.5.1, Alg. 15): when the whole object gives no grasp,
its components may. The object is decomposed; grasp frames are generated on each component, the
largest first (its inertial axes and extents: ObjectModel.part), while the contacts, collisions and
quality stay the whole object's; the components that gave none are decomposed again, until grasps
are found or LEVELS decompositions were made. The grasps of the level that found some are ranked by
quality (Fig. 4.11: a bottle whose body is too wide for the hand is grasped by its neck).

Inertial-axes decomposition cuts each component in two across its length (the plane normal to its
axis of smallest moment, through its mass centre: Alg. 12); the approximate convex decompositions
give all their components at once (one level): approximate_convex, the thesis' own (Lien-Amato,
lien_amato.py, the default: fast), or coacd (CoACD, slower, bounded).
"""
from __future__ import annotations

import time

from . import decomposition, lien_amato
from .planner import plan

METHODS = ("inertial_axes", "approximate_convex", "coacd")
LEVELS = {"inertial_axes": 3, "approximate_convex": 1, "coacd": 1}
SMALLEST = lien_amato.SMALLEST   # of the object's volume: smaller components are left ("small and less interesting")


def components(mesh, method: str, threshold: float = 0.05, volume: float | None = None) -> list:
    """One decomposition step of `mesh`, largest component first, those under SMALLEST of the
    object's `volume` (default: the mesh's) left out; an approximate convex decomposition's small
    parts that touch merged first (lien_amato.graspable: a mug's or a pitcher's handle, whole)."""
    volume = mesh.volume if volume is None else volume
    if method == "inertial_axes":
        parts = list(decomposition.inertial_axes_pairs(mesh)[0])
    elif method == "coacd":
        parts = decomposition.coacd_parts(mesh, threshold)
    else:
        return lien_amato.graspable(decomposition.approximate_convex(mesh, threshold)[0], volume, SMALLEST)
    return sorted([p for p in parts if p.volume >= SMALLEST * volume], key=lambda p: -p.volume)


def plan_by_parts(robot, obj, pose, obstacles=(), *, method: str = "", threshold: float = 0.05,
                  collect: int = 20, time_budget: float = 0.0, **kw):
    """Alg. 15: (grasps best first, counts, components tried). `method` "" plans on the whole
    object only (Alg. 7)."""
    t0 = time.perf_counter()
    grasps, counts = plan(robot, obj, pose, obstacles, collect=collect, time_budget=time_budget, **kw)
    tried = 0
    if grasps or not method:
        return grasps, counts, tried
    level = [obj.mesh]
    for _ in range(LEVELS[method]):
        found, undecided = [], []
        for mesh in level:
            for part in components(mesh, method, threshold, obj.inertia.volume):
                left = time_budget - (time.perf_counter() - t0) if time_budget else 0.0
                if len(found) >= collect or (time_budget and left <= 0):
                    continue
                g, c = plan(robot, obj, pose, obstacles, collect=collect - len(found), time_budget=left,
                            part=obj.part(part), **kw)
                tried += 1
                counts.add(c)
                found += g
                if not g:
                    undecided.append(part)
        if found:
            counts.seconds["total"] = time.perf_counter() - t0
            return sorted(found, key=lambda g: -g.quality), counts, tried
        level = undecided
    counts.seconds["total"] = time.perf_counter() - t0
    return [], counts, tried
