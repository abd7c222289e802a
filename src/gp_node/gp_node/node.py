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
"""
from __future__ import annotations

import hashlib
from types import SimpleNamespace

import numpy as np
from geometry_msgs.msg import Point, Vector3
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from genom import ETHER, Activity, BadInput, Component, GenomError, Input, Poster, Task
from imap_interfaces.msg import Grasp, GraspCounts, Objects
from imap_interfaces.srv import PlanGrasp, PlanGraspSet
from imap_robots import fingertip_placement, joint_state, load, mesh_msg
from imap_robots import params as P

from .mesh_check import MeshError, checked_mesh
from .planner import ObjectModel, plan, with_linf

DEFAULT_FRICTION = 0.5
SET_SIZE = 20


def init(m):
    return SimpleNamespace(models={}, notes={})


def check(c):
    r = c.req
    if r.end_effector not in ("", *P.END_EFFECTORS):
        raise BadInput(f"unknown end effector {r.end_effector!r} (one of {', '.join(P.END_EFFECTORS)})")
    if r.friction < 0 or r.time_budget < 0:
        raise BadInput("friction and time_budget must be >= 0")
    if not r.object_id and not r.mesh.triangles:
        raise BadInput("no object: give object_id or a mesh")
    if getattr(r, "plan_approach", False):
        raise GenomError("gp::not_implemented", "plan_approach needs the path planner (PP_op, "
                         "/gp/plan_path), which is not there yet")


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
    objects = a.read("objects")
    scene = list(objects.objects) if objects else []
    if r.object_id:
        match = [o for o in scene if o.id == r.object_id]
        if not match:
            raise GenomError("gp::unknown_object", f"no object {r.object_id!r} on /objmod/objects "
                             f"(known: {[o.id for o in scene]})")
        target = match[0]
        v, f = mesh_msg.to_arrays(target.mesh)
        pose = mesh_msg.pose_matrix(target.pose)
    else:
        v, f = mesh_msg.to_arrays(r.mesh)
        pose = mesh_msg.pose_matrix(r.pose)
    obstacles = []
    for o in [o for o in scene if o.id != r.object_id] + list(r.obstacles):
        ov, of = mesh_msg.to_arrays(o.mesh)
        if len(ov) and len(of):
            obstacles.append((o.id or f"obstacle{len(obstacles)}", ov, of, mesh_msg.pose_matrix(o.pose)))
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
    grasps, counts = plan(robot, model, pose, obstacles, free_hand=r.free_hand, seed=r.seed,
                          collect=collect, friction=mu, time_budget=r.time_budget, start=start)
    a.rep.counts = counts_msg(counts)
    if not grasps:
        if counts.collision_free and not r.free_hand:
            raise GenomError("gp::unreachable", f"no collision-free robot configuration reaches "
                             f"the grasps: {counts.summary()}")
        raise GenomError("gp::no_grasp", f"{counts.summary()}" + (f" ({note})" if note else ""))
    a.rep.detail = note
    return robot, model, pose, grasps, mu


def plan_grasp(a):
    robot, model, pose, grasps, mu = _search(a, a.req.max_grasps or SET_SIZE)
    best = with_linf(model, pose, grasps[0], mu)
    if best.configuration is not None:  # thesis 3.6: the fingers closed until contact
        q, _ = fingertip_placement.close(robot, best.configuration, model.mesh.vertices,
                                         model.mesh.faces, pose)
        best.configuration = q
    a.rep.grasp = grasp_msg(robot, a.req.object_id, best, a.req.free_hand)
    a.write("grasp", a.rep.grasp)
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
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
