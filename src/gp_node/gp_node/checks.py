"""gP's request checks (validators: a refused request changes nothing, genom::bad_input)."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from genom import BadInput, GenomError
from imap_core.poses import pose_problem
from imap_robots import params as P

from .nonconvex import METHODS
from .path_planning import PLANNERS

HUMAN_HAND = "human_hand"
MAX_FACES = 500_000   # triangles (and vertices) of an inline mesh, as ObjMod's max_faces default


def known_end_effector(name: str) -> None:
    if name not in ("", *P.END_EFFECTORS):
        raise BadInput(f"unknown end effector {name!r} (one of {', '.join(P.END_EFFECTORS)})")


def pose(msg, what: str, zero_is_identity: bool = True) -> None:
    """A request's pose within the workspace, with a unit quaternion (imap_core.poses.pose_problem)."""
    p, q = msg.position, msg.orientation
    why = pose_problem((p.x, p.y, p.z), (q.x, q.y, q.z, q.w), zero_is_identity)
    if why:
        raise BadInput(f"{what}: {why}")


def object_given(r) -> None:
    if not r.object_id and not r.mesh.triangles and not len(r.triangles):
        raise BadInput("no object: give object_id or a mesh")
    check_meshes(r)
    flat_mesh(r)
    if hasattr(r, "pose") and not r.object_id:
        pose(r.pose, "pose")


def check_meshes(r) -> None:
    """A request's inline meshes (its object's, its obstacles') within ObjMod's default mesh limit
    (issue 14: a huge mesh is refused before any work)."""
    meshes = [("mesh", r.mesh)] if hasattr(r, "mesh") else []
    meshes += [(f"obstacles[{k}].mesh", o.mesh) for k, o in enumerate(getattr(r, "obstacles", []))]
    if hasattr(r, "triangles"):   # the flat form
        meshes.append(("vertices/triangles", SimpleNamespace(triangles=range(len(r.triangles) // 3),
                                                             vertices=range(len(r.vertices) // 3))))
    for k, o in enumerate(getattr(r, "obstacles", [])):
        pose(o.pose, f"obstacles[{k}].pose")
    for what, m in meshes:
        if len(m.triangles) > MAX_FACES or len(m.vertices) > MAX_FACES:
            raise BadInput(f"{what}: {len(m.triangles)} triangles, {len(m.vertices)} vertices "
                           f"(at most {MAX_FACES} each)")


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


def check_placements(c):
    check_meshes(c.req)


def joint_state(msg, robot_name: str, what: str) -> None:
    """A request's joint state fits the robot of `robot_name` (an end effector's name: its robot
    model): as many positions as names, each name once and the robot's (BadInput otherwise)."""
    from imap_robots import load

    names = list(msg.name)
    if len(names) != len(msg.position):
        raise BadInput(f"{what}: {len(names)} joint names but {len(msg.position)} positions")
    if len(set(names)) != len(names):
        raise BadInput(f"{what}: a joint named twice")
    unknown = sorted(set(names) - set(load(robot_name or "gripper3").names))
    if unknown:
        raise BadInput(f"{what}: unknown joints {', '.join(map(repr, unknown[:5]))}")


def check_compatibility(c):
    g = c.req.grasp
    known_end_effector(g.end_effector)
    joint_state(g.configuration, g.end_effector, "grasp.configuration")
    pose(g.grasp_frame, "grasp.grasp_frame")
    pose(c.req.target, "target")


def check_path(c):
    r = c.req
    known_end_effector(r.end_effector)
    if r.planner not in ("", *PLANNERS):
        raise GenomError("gp::unknown_planner", f"{r.planner!r} (one of {', '.join(PLANNERS)})")
    if min(r.time_budget, r.depart, r.approach, r.lift) < 0:
        raise BadInput("time_budget, depart, approach and lift must be >= 0")
    if not r.goal.name:
        raise BadInput("no goal configuration")
    joint_state(r.goal, r.end_effector, "goal")
    joint_state(r.start, r.end_effector, "start")
    check_meshes(r)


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
    if r.second_end_effector != HUMAN_HAND:       # the receiver may be the human (thesis 3.7.1)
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
    p = r.target.position
    pose(r.target, "target", zero_is_identity=False)
    if not (p.x or p.y or p.z) and not r.support_id:
        raise BadInput("no goal: give a target pose or a support_id")
