"""gP's request checks (validators: a refused request changes nothing, genom::bad_input)."""
from __future__ import annotations

import numpy as np

from genom import BadInput, GenomError
from imap_robots import params as P

from .nonconvex import METHODS
from .path_planning import PLANNERS


def known_end_effector(name: str) -> None:
    if name not in ("", *P.END_EFFECTORS):
        raise BadInput(f"unknown end effector {name!r} (one of {', '.join(P.END_EFFECTORS)})")


def object_given(r) -> None:
    if not r.object_id and not r.mesh.triangles and not len(r.triangles):
        raise BadInput("no object: give object_id or a mesh")
    flat_mesh(r)


def flat_mesh(r) -> None:
    """The flat mesh fields: triples, and triangles indexing the vertices."""
    n, t = len(r.vertices), np.asarray(r.triangles)
    if n % 3 or len(t) % 3:
        raise BadInput(f"flat mesh: {n} vertex coordinates and {len(t)} triangle indices (each a multiple of 3)")
    if len(t) and t.max() >= n // 3:
        raise BadInput(f"flat mesh: triangles index vertices outside 0..{n // 3 - 1}")


def check(c):
    r = c.req
    known_end_effector(r.end_effector)
    if r.friction < 0 or r.time_budget < 0:
        raise BadInput("friction and time_budget must be >= 0")
    object_given(r)
    if r.decomposition not in ("", *METHODS):
        raise BadInput(f"unknown decomposition {r.decomposition!r} (one of {', '.join(METHODS)}, or none)")


def check_path(c):
    r = c.req
    known_end_effector(r.end_effector)
    if r.planner not in ("", *PLANNERS):
        raise GenomError("gp::unknown_planner", f"{r.planner!r} (one of {', '.join(PLANNERS)})")
    if min(r.time_budget, r.depart, r.approach, r.lift) < 0:
        raise BadInput("time_budget, depart, approach and lift must be >= 0")
    if not r.goal.name:
        raise BadInput("no goal configuration")
    if len(r.goal.name) != len(r.goal.position) or len(r.start.name) != len(r.start.position):
        raise BadInput("joint names and positions differ in length")


def check_decompose(c):
    r = c.req
    object_given(r)
    if r.method not in ("", *METHODS):
        raise BadInput(f"unknown method {r.method!r} (one of {', '.join(METHODS)})")
    if not -1 <= r.axis <= 2 or r.threshold < 0:
        raise BadInput(f"axis {r.axis} (-1, 0, 1 or 2) or threshold {r.threshold} (>= 0) out of range")


def check_double(c):
    r = c.req
    known_end_effector(r.end_effector)
    known_end_effector(r.second_end_effector)
    if r.friction < 0:
        raise BadInput("friction must be >= 0")
    object_given(r)


def check_regrasp(c):
    r = c.req
    known_end_effector(r.end_effector)
    if not r.object_id:
        raise BadInput("no object_id")
    if r.time_budget < 0:
        raise BadInput("time_budget must be >= 0")
    q, p = r.target.orientation, r.target.position
    if abs(np.linalg.norm([q.x, q.y, q.z, q.w]) - 1) > 1e-3:
        raise BadInput("target orientation is not a unit quaternion")
    if not (p.x or p.y or p.z) and not r.support_id:
        raise BadInput("no goal: give a target pose or a support_id")
