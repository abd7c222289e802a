"""gP: the grasp planner (thesis chapter 3, Fig. 5.4) as a GenoM module.

    component gp
      port in  imap_interfaces::Objects objmod/objects;      -- object models and the scene
      port in  sensor_msgs::JointState qarm/state;           -- the robot's start configuration
      port out imap_interfaces::Grasp grasp;
      port out trajectory_msgs::JointTrajectory path;
      task planner { aperiodic };
      activity plan_grasp (GP_op)     { throws unknown_object, not_watertight, degenerate_mesh,
                                        no_grasp, unreachable };
      activity plan_grasp_set (SG_op) { same };
      activity plan_path (PP_op)      { throws unknown_object, unknown_planner, start_in_collision,
                                        goal_in_collision, no_path };
      activity stable_placements (SP_op) { throws unknown_object, unknown_support, no_placement };
      activity check_compatibility (CT_op) { throws unknown_object, incompatible };
      activity decompose (OD_op)      { throws unknown_object, not_watertight, degenerate_mesh,
                                        no_partition };
      activity plan_double_grasp (IGP_op) { throws unknown_object, not_watertight, degenerate_mesh,
                                        no_double_grasp };
"""
from __future__ import annotations

import hashlib
import time
from types import SimpleNamespace

import numpy as np
from geometry_msgs.msg import Point, Vector3
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from genom import ETHER, Activity, BadInput, Component, GenomError, Input, Poster, Task
from imap_interfaces.msg import Grasp, GraspCounts, Objects, Placement
from imap_interfaces.srv import (CheckCompatibility, Decompose, PlanDoubleGrasp, PlanGrasp, PlanGraspSet, PlanPath,
                                 StablePlacements)
from imap_robots import fingertip_placement, joint_state, load, mesh_msg
from imap_robots import params as P
from imap_robots.scene import Scene
from imap_robots.tool_line import offset_configuration, tool_line

from . import decomposition, path_planning, placements, world
from .compatibility import placing_configuration
from .double_grasp import plan_double
from .mesh_check import MeshError, checked_mesh
from .nonconvex import METHODS, plan_by_parts
from .planner import ObjectModel, with_linf

APPROACH = 0.08   # m: straight pre-grasp approach along the tool's Z (plan_approach)
LIFT = 0.05       # m: transfer paths lift the object this much first, lower it last
PRESHAPE = (0.01, np.radians(12))   # fingers opened from the grasp for the approach (m, rad)

DEFAULT_FRICTION = 0.5
SET_SIZE = 20


def init(m):
    return SimpleNamespace(models={}, notes={}, planners=world.Planners())


def _known_end_effector(name: str) -> None:
    if name not in ("", *P.END_EFFECTORS):
        raise BadInput(f"unknown end effector {name!r} (one of {', '.join(P.END_EFFECTORS)})")


def _object_given(r) -> None:
    if not r.object_id and not r.mesh.triangles:
        raise BadInput("no object: give object_id or a mesh")


def check(c):
    r = c.req
    _known_end_effector(r.end_effector)
    if r.friction < 0 or r.time_budget < 0:
        raise BadInput("friction and time_budget must be >= 0")
    _object_given(r)
    if r.decomposition not in ("", *METHODS):
        raise BadInput(f"unknown decomposition {r.decomposition!r} (one of {', '.join(METHODS)}, or none)")


def _objects(a, *needed, wait: float = 5.0):
    """ObjMod's poster, waiting a little for the objects a request names (a graph just started)."""
    deadline = time.monotonic() + wait
    while True:
        objects = a.read("objects")
        have = {o.id for o in objects.objects} if objects else set()
        if all(n in have for n in needed if n) or time.monotonic() > deadline:
            return objects
        time.sleep(0.05)


def _model(ids, vertices, faces):
    """The object's planning model (mass properties, ray caster, BVH), cached by mesh content."""
    key = hashlib.sha1(np.ascontiguousarray(vertices, float).tobytes() +
                       np.ascontiguousarray(faces, np.int64).tobytes()).hexdigest()
    if key not in ids.models:
        try:
            mesh, note = checked_mesh(vertices, faces)
        except MeshError as e:
            raise GenomError(e.name, e.detail) from None
        if len(ids.models) > 32:
            ids.models.clear()
        ids.models[key] = ObjectModel.build(mesh)
        ids.notes[key] = note
    return ids.models[key], ids.notes[key]


def _problem(a):
    """The object model, its pose, the obstacles and the start configuration of a request."""
    r = a.req
    objs = world.objects(_objects(a, r.object_id))
    if r.object_id:
        if r.object_id not in objs:
            raise GenomError("gp::unknown_object", f"no object {r.object_id!r} on /objmod/objects "
                             f"(known: {sorted(objs)})")
        target = objs.pop(r.object_id)
        v, f, pose = target.vertices, target.faces, target.pose
    else:
        v, f = mesh_msg.to_arrays(r.mesh)
        pose = mesh_msg.pose_matrix(r.pose)
    objs.update(world.objects(None, r.obstacles))
    obstacles = [(k, o.vertices, o.faces, o.pose) for k, o in objs.items()]
    robot = load(r.end_effector or "gripper3")
    state = a.read("state")
    start = None
    if state is not None and not r.free_hand:
        try:
            start = joint_state.from_msg(robot, state)[robot.base_idx]
        except ValueError:
            start = None  # a state of another end effector: the base pose is still meaningful
    model, note = _model(a.ids, v, f)
    return robot, model, note, pose, obstacles, start


def grasp_msg(robot, obj_id, g, free_hand) -> Grasp:
    msg = Grasp(object_id=obj_id, end_effector=robot.end_effector,
                grasp_frame=mesh_msg.matrix_pose(g.frame),
                contacts=[Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in g.contacts],
                normals=[Vector3(x=float(n[0]), y=float(n[1]), z=float(n[2])) for n in g.normals],
                facets=[int(k) for k in g.faces], quality=g.quality, quality_l1=g.quality_l1,
                quality_linf=g.quality_linf, penalty=g.penalty, force_closure=True)
    if g.configuration is not None and not free_hand:
        msg.configuration = joint_state.to_msg(robot, g.configuration)
    return msg


def counts_msg(c) -> GraspCounts:
    s = c.seconds
    return GraspCounts(generated=c.generated, within_stroke=c.within_stroke,
                       force_closure=c.force_closure, collision_free=c.collision_free,
                       reachable=c.reachable, seconds_generate=s.get("generate", 0.0),
                       seconds_force_closure=s.get("force_closure", 0.0),
                       seconds_quality=s.get("quality", 0.0), seconds_collision=s.get("collision", 0.0),
                       seconds_reach=s.get("reach", 0.0), seconds_total=s.get("total", 0.0))


def _search(a, collect):
    r = a.req
    robot, model, note, pose, obstacles, start = _problem(a)
    mu = r.friction or DEFAULT_FRICTION
    try:
        grasps, counts, parts = plan_by_parts(robot, model, pose, obstacles, method=r.decomposition,
                                              free_hand=r.free_hand, seed=r.seed, collect=collect,
                                              friction=mu, time_budget=r.time_budget, start=start)
    except decomposition.DecompositionError as e:
        raise GenomError(e.name, f"decomposing the object (no grasp on it whole): {e.detail}") from None
    a.rep.counts = counts_msg(counts)
    a.rep.counts.components = parts
    if grasps and parts:
        note = "; ".join(x for x in (note, f"grasps on its components ({r.decomposition}, {parts} tried)") if x)
    if not grasps:
        if counts.collision_free and not r.free_hand:
            raise GenomError("gp::unreachable", f"no collision-free robot configuration reaches "
                             f"the grasps: {counts.summary()}")
        raise GenomError("gp::no_grasp", f"{counts.summary()}" + (f" ({note})" if note else ""))
    a.rep.detail = note
    return robot, model, pose, grasps, mu


def plan_grasp(a):
    robot, model, pose, grasps, mu = _search(a, a.req.max_grasps or SET_SIZE)
    best = grasps[0]
    if a.req.plan_approach and not a.req.free_hand:  # the best grasp with an approach path
        best, a.rep.approach = _approach(a, robot, grasps)
        a.write("path", a.rep.approach)
    best = with_linf(model, pose, best, mu)
    if best.configuration is not None:  # thesis 3.6: the fingers closed until contact
        q, _ = fingertip_placement.close(robot, best.configuration, model.mesh.vertices,
                                         model.mesh.faces, pose)
        best.configuration = q
    a.rep.grasp = grasp_msg(robot, a.req.object_id, best, a.req.free_hand)
    a.write("grasp", a.rep.grasp)
    return ETHER


def _approach(a, robot, grasps):
    """The first ranked grasp with a collision-free path from the current configuration to it,
    ending with a straight approach along the tool's Z."""
    start = _current(a, robot)
    objs = world.objects(a.read("objects"), a.req.obstacles)
    if not a.req.object_id:
        objs["object"] = world.WorldObject(_inline_model(a.req.mesh, a.req.pose))
    errors = []
    for g in grasps[:5]:
        goal = g.configuration.copy()
        goal[robot.finger_idx] = start[robot.finger_idx]
        planner = a.ids.planners.get(robot, objs, start, goal, fingers=start[robot.finger_idx])
        goal[robot.finger_idx] = preshape(robot, g.configuration[robot.finger_idx])
        try:
            res = path_planning.plan_with_ends(planner, start, goal, goal_ends=_approach_ends(robot, start, goal, APPROACH),
                                               time_budget=2.0)
        except path_planning.PathError as e:
            errors.append(e.name)
            continue
        return g, path_msg(robot, res.path)
    raise GenomError("gp::no_path", f"no approach path to the {min(5, len(grasps))} best grasps: {errors}")


def preshape(robot, fingers):
    """The fingers opened a little from their grasp values, for the last straight approach."""
    if robot.end_effector == "gripper3":
        return np.clip(fingers + PRESHAPE[0], *P.GRIPPER3_STROKE)
    inner = np.clip(fingers[[2, 4, 6]] - PRESHAPE[1], *P.BH_INNER_RANGE)
    return robot.barrett_joints(fingers[0], inner)


def _approach_ends(robot, start, goal, distance):
    """Pre-grasp (tool `distance` back along its Z, start fingers), fingers pre-shaped there, then
    the tool in a straight line (configurations 1 cm apart) to the goal."""
    line = _line_from(robot, goal, -distance * robot.frame_pose(goal, "tool")[:3, 2])
    if line is None:
        return [None]
    line = line[::-1][:-1]             # pre-grasp ... up to the goal (excluded)
    pre_open = line[0].copy()
    pre_open[robot.finger_idx] = start[robot.finger_idx]
    return [pre_open, *line]


def _line_from(robot, q, offset):
    """Configurations from q (first) moving the tool by `offset` (world) in a straight line, or None."""
    end = offset_configuration(robot, q, offset)
    return None if end is None else tool_line(robot, q, end)


def _inline_model(mesh, pose):
    from imap_interfaces.msg import ObjectModel as ObjectModelMsg

    return ObjectModelMsg(id="object", mesh=mesh, pose=pose)


def _current(a, robot, msg=None):
    """The robot's configuration: `msg`'s joints over the current state (/qarm/state)."""
    state = a.read("state")
    q = robot.neutral()
    if state is not None:
        try:
            q = joint_state.from_msg(robot, state)
        except ValueError:
            pass
    if msg is not None and msg.name:
        try:
            q = joint_state.from_msg(robot, msg, q)
        except ValueError as e:
            raise BadInput(str(e)) from None
    return q


def path_msg(robot, path) -> JointTrajectory:
    from trajectory_msgs.msg import JointTrajectoryPoint

    return JointTrajectory(joint_names=list(robot.names),
                           points=[JointTrajectoryPoint(positions=[float(x) for x in q]) for q in path])


def check_path(c):
    r = c.req
    _known_end_effector(r.end_effector)
    if r.planner not in ("", *path_planning.PLANNERS):
        raise GenomError("gp::unknown_planner", f"{r.planner!r} (one of {', '.join(path_planning.PLANNERS)})")
    if min(r.time_budget, r.depart, r.approach, r.lift) < 0:
        raise BadInput("time_budget, depart, approach and lift must be >= 0")
    if not r.goal.name:
        raise BadInput("no goal configuration")
    if len(r.goal.name) != len(r.goal.position) or len(r.start.name) != len(r.start.position):
        raise BadInput("joint names and positions differ in length")


def plan_path(a):
    r = a.req
    robot = load(r.end_effector or "gripper3")
    start = _current(a, robot, r.start if r.start.name else None)
    goal = joint_state.from_msg(robot, r.goal, start) if r.goal.name else start
    fingers_given = any(n in robot.finger_names for n in r.goal.name)
    for name, q in (("start", start), ("goal", goal)):
        bad = joint_state.limit_violations(robot, np.arange(len(q)), q)
        if bad:
            raise BadInput(f"{name} out of the joint limits: {bad}")
    objs = world.objects(_objects(a, r.holding), r.obstacles)
    fingers = start[robot.finger_idx]
    in_tool, ends = None, None
    if r.holding:
        if r.holding not in objs:
            raise GenomError("gp::unknown_object", f"no object {r.holding!r} (known: {sorted(objs)})")
        in_tool = np.linalg.inv(robot.frame_pose(start, "tool")) @ objs[r.holding].pose
        ends = a.ids.planners.get(robot, {k: o for k, o in objs.items() if k != r.holding}, start, goal,
                                  fingers=fingers).checker
    planner = a.ids.planners.get(robot, objs, start, goal, r.holding, in_tool, fingers)
    up = np.array([0.0, 0.0, r.lift or (LIFT if r.holding else 0.0)])
    start_ends, goal_ends = [], []
    if r.depart or up[2]:
        line = _line_from(robot, start, -r.depart * robot.frame_pose(start, "tool")[:3, 2] if r.depart else up)
        start_ends = [None] if line is None else list(line[1:])
    if r.approach:
        if fingers_given:  # the approach with the fingers pre-shaped to the goal's
            goal[robot.finger_idx] = preshape(robot, goal[robot.finger_idx])
        else:
            goal[robot.finger_idx] = start[robot.finger_idx]
        goal_ends = _approach_ends(robot, start, goal, r.approach)
    elif up[2]:
        line = _line_from(robot, goal, up)
        goal_ends = [None] if line is None else list(line[::-1][:-1])
    if not r.approach:
        goal[robot.finger_idx] = start[robot.finger_idx]
    try:
        res = path_planning.plan_with_ends(planner, start, goal, start_ends, goal_ends, ends,
                                           planner=r.planner or "rrt_connect",
                                           time_budget=r.time_budget or 5.0, seed=r.seed)
    except path_planning.PathError as e:
        raise GenomError(e.name, e.detail) from None
    a.rep.path = path_msg(robot, res.path)
    a.rep.planner, a.rep.seconds, a.rep.states = res.planner, res.seconds, len(res.path)
    a.rep.resolution, a.rep.length, a.rep.base_moves = res.resolution, res.length, res.base_moves
    a.write("path", a.rep.path)
    return ETHER


def _object(a, object_id, inline_mesh=None):
    objs = world.objects(_objects(a, object_id, getattr(a.req, "support_id", "")))
    if object_id:
        if object_id not in objs:
            raise GenomError("gp::unknown_object", f"no object {object_id!r} (known: {sorted(objs)})")
        o = objs[object_id]
        v, f = o.vertices, o.faces
    else:
        v, f = mesh_msg.to_arrays(inline_mesh)
    model, _ = _model(a.ids, v, f)
    return objs, model


def stable_placements(a):
    r = a.req
    _object_given(r)
    objs, model = _object(a, r.object_id, r.mesh)
    support = objs.get(r.support_id)
    if support is None:
        raise GenomError("gp::unknown_support", f"no support {r.support_id!r} (known: "
                         f"{sorted(k for k, o in objs.items() if o.fixed)})")
    top, polygon = placements.support_top(support.world_vertices())
    xy = (r.near.x, r.near.y) if (r.near.x or r.near.y) else tuple(polygon.mean(0))
    others = [(k, o.vertices, o.faces, o.pose) for k, o in objs.items() if k not in (r.object_id, r.support_id)]
    clear = _obstacle_check(others)
    out = []
    for p in placements.stable_placements(model.mesh, model.inertia.center):
        pose = placements.placement_pose(model.mesh, p, top, xy, r.yaw)
        hull = model.mesh.convex_hull.vertices @ pose[:3, :3].T + pose[:3, 3]
        foot = hull[hull[:, 2] < top + 1e-4, :2]
        if not placements.inside_polygon(foot, polygon) or not clear(model, pose):
            continue
        out.append(Placement(object_id=r.object_id, support_id=r.support_id, pose=mesh_msg.matrix_pose(pose),
                             face=p.face, margin=p.margin))
        if r.max_placements and len(out) >= r.max_placements:
            break
    if not out:
        raise GenomError("gp::no_placement", f"no stable placement of {r.object_id or 'the object'} on "
                         f"{r.support_id} at ({xy[0]:.3f}, {xy[1]:.3f})")
    a.rep.placements = out
    return ETHER


def _obstacle_check(others):
    """f(model, pose) -> True if the object at pose is free of the other objects (coal)."""
    import coal

    from imap_robots import collision

    geoms = [(collision.mesh_bvh(v, f), collision.transform(p)) for _, v, f, p in others]

    def free(model, pose):
        tf = collision.transform(pose)
        for g, gtf in geoms:
            if coal.collide(model.bvh, tf, g, gtf, coal.CollisionRequest(), coal.CollisionResult()):
                return False
        return True
    return free


def check_compatibility(a):
    r = a.req
    robot = load(r.grasp.end_effector or "gripper3")
    objs, model = _object(a, r.object_id)
    held = objs[r.object_id]
    if not r.grasp.configuration.name:
        raise BadInput("the grasp has no robot configuration (plan it with free_hand false)")
    q_grasp = joint_state.from_msg(robot, r.grasp.configuration)
    grasp_in_object = np.linalg.inv(held.pose) @ mesh_msg.pose_matrix(r.grasp.grasp_frame)
    target = mesh_msg.pose_matrix(r.target)
    in_tool = np.linalg.inv(grasp_in_object)
    others = [(k, o.vertices, o.faces, o.pose) for k, o in objs.items() if k != r.object_id]
    scene = Scene(robot, others, attached=(r.object_id, held.vertices, held.faces, in_tool))
    state = a.read("state")
    start_base = _current(a, robot)[robot.base_idx] if state is not None else None
    q, tool = placing_configuration(robot, scene, grasp_in_object, target, q_grasp[robot.finger_idx],
                                    seed=r.seed, start_base=start_base)
    a.rep.tool_frame = mesh_msg.matrix_pose(tool)
    if q is None:
        raise GenomError("gp::incompatible", f"no collision-free robot configuration holds "
                         f"{r.object_id} with this grasp at the target")
    a.rep.configuration = joint_state.to_msg(robot, q)
    return ETHER


def check_decompose(c):
    r = c.req
    _object_given(r)
    if r.method not in ("", *METHODS):
        raise BadInput(f"unknown method {r.method!r} (one of {', '.join(METHODS)})")
    if not -1 <= r.axis <= 2 or r.threshold < 0:
        raise BadInput(f"axis {r.axis} (-1, 0, 1 or 2) or threshold {r.threshold} (>= 0) out of range")


def decompose(a):
    t0 = time.perf_counter()
    r = a.req
    _, model = _object(a, r.object_id, r.mesh)
    try:
        if r.method == "approximate_convex":
            parts = decomposition.approximate_convex(model.mesh, r.threshold or 0.05)
        else:
            pairs = decomposition.inertial_axes_pairs(model.mesh)
            parts = [p for pair in (pairs if r.axis < 0 else [pairs[r.axis]]) for p in pair]
    except decomposition.DecompositionError as e:
        raise GenomError(e.name, e.detail) from None
    a.rep.parts = [mesh_msg.from_arrays(p.vertices, p.faces) for p in parts]
    a.rep.volumes = [float(p.volume) for p in parts]
    a.rep.concavity = decomposition.concavity(model.mesh)
    a.rep.seconds = time.perf_counter() - t0
    return ETHER


def check_double(c):
    r = c.req
    _known_end_effector(r.end_effector)
    _known_end_effector(r.second_end_effector)
    if r.friction < 0:
        raise BadInput("friction must be >= 0")
    _object_given(r)


def plan_double_grasp(a):
    r = a.req
    objs, model = _object(a, r.object_id, r.mesh)
    pose = objs[r.object_id].pose if r.object_id else mesh_msg.pose_matrix(r.pose)
    giver = load(r.end_effector or "gripper3")
    receiver = load(r.second_end_effector or giver.end_effector)
    mu = r.friction or DEFAULT_FRICTION
    try:
        first, second, parts, tried, counts = plan_double(giver, receiver, model, pose, friction=mu, seed=r.seed)
    except decomposition.DecompositionError as e:
        raise GenomError(e.name, f"decomposing the object: {e.detail}") from None
    a.rep.pairs_tried, a.rep.counts = tried, counts_msg(counts)
    if first is None:
        raise GenomError("gp::no_double_grasp", f"no pair of components of {tried} gave two grasps with the hands "
                         f"apart: {counts.summary()}")
    a.rep.first = grasp_msg(giver, r.object_id, with_linf(model, pose, first, mu), True)
    a.rep.second = grasp_msg(receiver, r.object_id, with_linf(model, pose, second, mu), True)
    a.rep.components = [mesh_msg.from_arrays(p.vertices, p.faces) for p in parts]
    return ETHER


def plan_grasp_set(a):
    robot, model, pose, grasps, mu = _search(a, a.req.max_grasps or SET_SIZE)
    a.rep.grasps = [grasp_msg(robot, a.req.object_id, g, a.req.free_hand) for g in grasps]
    a.write("grasp", a.rep.grasps[0])
    return ETHER


component = Component(
    name="gp",
    parameters={"qarm": "qarm", "objmod": "objmod"},
    init=init,
    inputs=[Input("objects", "/{objmod}/objects", Objects), Input("state", "/{qarm}/state", JointState)],
    posters=[Poster("grasp", Grasp), Poster("path", JointTrajectory)],
    tasks=[Task("planner")],
    services=[
        Activity("plan_grasp", PlanGrasp, task="planner", validate=check,
                 throws=["unknown_object", "not_watertight", "degenerate_mesh", "no_grasp", "unreachable"],
                 codels={"start": plan_grasp}),
        Activity("plan_grasp_set", PlanGraspSet, task="planner", validate=check,
                 throws=["unknown_object", "not_watertight", "degenerate_mesh", "no_grasp", "unreachable"],
                 codels={"start": plan_grasp_set}),
        Activity("plan_path", PlanPath, task="planner", validate=check_path,
                 throws=["unknown_object", "unknown_planner", "start_in_collision", "goal_in_collision",
                         "no_path"],
                 codels={"start": plan_path}),
        Activity("stable_placements", StablePlacements, task="planner",
                 throws=["unknown_object", "unknown_support", "no_placement"],
                 codels={"start": stable_placements}),
        Activity("check_compatibility", CheckCompatibility, task="planner",
                 throws=["unknown_object", "incompatible"],
                 codels={"start": check_compatibility}),
        Activity("plan_double_grasp", PlanDoubleGrasp, task="planner", validate=check_double,
                 throws=["unknown_object", "not_watertight", "degenerate_mesh", "no_double_grasp"],
                 codels={"start": plan_double_grasp}),
        Activity("decompose", Decompose, task="planner", validate=check_decompose,
                 throws=["unknown_object", "not_watertight", "degenerate_mesh", "no_partition"],
                 codels={"start": decompose}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)


# RG_op (thesis 2.1.7): the manipulation graph of gp_node.regrasp; one block, added to gP's services.
import dataclasses  # noqa: E402

from imap_interfaces.msg import ManipulationStep  # noqa: E402
from imap_interfaces.srv import Regrasp  # noqa: E402

from . import regrasp as rg  # noqa: E402


def check_regrasp(c):
    r = c.req
    _known_end_effector(r.end_effector)
    if not r.object_id:
        raise BadInput("no object_id")
    if r.time_budget < 0:
        raise BadInput("time_budget must be >= 0")
    q, p = r.target.orientation, r.target.position
    if abs(np.linalg.norm([q.x, q.y, q.z, q.w]) - 1) > 1e-3:
        raise BadInput("target orientation is not a unit quaternion")
    if not (p.x or p.y or p.z) and not r.support_id:
        raise BadInput("no goal: give a target pose or a support_id")


def regrasp(a):
    r = a.req
    objs = world.objects(_objects(a, r.object_id, r.support_id))
    if r.object_id not in objs:
        raise GenomError("gp::unknown_object", f"no object {r.object_id!r} (known: {sorted(objs)})")
    held = objs.pop(r.object_id)
    supports = {k: o.world_vertices() for k, o in objs.items() if o.msg.support}
    if r.support_id and r.support_id not in supports:
        raise GenomError("gp::unknown_support", f"no support {r.support_id!r} (known: {sorted(supports)})")
    robot = load(r.end_effector or "gripper3")
    model, _ = _model(a.ids, held.vertices, held.faces)
    obstacles = [(k, o.vertices, o.faces, o.pose) for k, o in objs.items()]
    if not hasattr(a.ids, "graphs"):
        a.ids.graphs = rg.Graphs()
    graph = a.ids.graphs.get(robot, model, obstacles, r.seed)
    p = r.target.position
    target = mesh_msg.pose_matrix(r.target) if (p.x or p.y or p.z) else None
    near = (r.near.x, r.near.y) if (r.near.x or r.near.y) else None
    base = _current(a, robot)[robot.base_idx] if a.read("state") is not None else None
    try:
        steps, counts = rg.plan(graph, held.pose, supports, target, r.support_id, near, r.time_budget, base)
    except rg.NoRegrasp as e:
        _regrasp_counts(a.rep, e.counts)
        raise GenomError(e.name, e.detail) from None
    except ValueError as e:
        raise BadInput(str(e)) from None
    _regrasp_counts(a.rep, counts)
    a.rep.steps = [ManipulationStep(grasp=grasp_msg(robot, r.object_id, s.grasp, False),
                                    placement=mesh_msg.matrix_pose(s.place.pose), support_id=s.place.support,
                                    grasp_configuration=joint_state.to_msg(robot, s.grasp.configuration),
                                    release_configuration=joint_state.to_msg(robot, s.release),
                                    release_height=rg.RELEASE_HEIGHT) for s in steps]
    a.rep.detail = f"{len(steps)} steps ({len(steps) - 1} re-placements): {counts.summary()}"
    return ETHER


def _regrasp_counts(rep, c):
    rep.placements, rep.grasps, rep.nodes_explored, rep.nodes_valid = c.placements, c.grasps, c.explored, c.valid
    rep.nodes_checked, rep.edges, rep.seconds = c.checked, c.edges, c.seconds


component = dataclasses.replace(component, services=[*component.services, Activity(
    "regrasp", Regrasp, task="planner", validate=check_regrasp,
    throws=["unknown_object", "unknown_support", "no_regrasp"], codels={"start": regrasp})])
