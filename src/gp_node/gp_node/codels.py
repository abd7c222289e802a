"""gP's codels (thesis chapter 3 and 2.1, Fig. 5.4): each converts its request to arrays (inputs.py,
the world model world.py), makes one call of a plain function and converts the result to the reply
(msgs.py). node.py declares them as the module's activities.
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
from sensor_msgs.msg import JointState

from genom import ETHER, BadInput, GenomError, convert
from imap_interfaces.msg import ObjectModel as ObjectModelMsg
from imap_robots import fingertip_placement, joint_state, load
from imap_robots.human_hand import HumanHand
from imap_robots.scene import Scene

from . import decomposition, inputs, motions, path_planning, placements, regrasp as rg
from .checks import object_given
from .compatibility import placing_configuration
from .double_grasp import end_effector, plan_double, too_small
from .msgs import counts_msg, grasp_msg, meshes_msg, path_msg, placement_msgs, regrasp_counts, step_msgs
from .nonconvex import plan_by_parts
from .placement_cache import PlacementCache
from .planner import with_linf
from .reach import finger_joints
from .world import WorldModel

SET_SIZE = 20


def init(m):
    return SimpleNamespace(world=WorldModel(read=m.read), graphs=rg.Graphs(), placements=PlacementCache())


def _search(a, collect):
    """GP_op / SG_op's search: (robot, model, pose, world, grasps, friction)."""
    r = a.req
    objs = inputs.world(a, r.obstacles)
    model, note, pose = inputs.target(a, dict(objs), r.object_id, r.pose)
    robot = load(r.end_effector or "gripper3")
    start = None if r.free_hand else inputs.base(a, robot)
    obstacles = a.ids.world.obstacles(objs, but=r.object_id)
    mu = r.friction or a.params.friction
    try:
        grasps, counts, parts = plan_by_parts(robot, model, pose, obstacles, method=r.decomposition,
                                              free_hand=r.free_hand, seed=r.seed, collect=collect,
                                              friction=mu, time_budget=r.time_budget, start=start)
    except decomposition.DecompositionError as e:
        raise decomposition.DecompositionError(e.name, f"decomposing the object (no grasp on it whole): {e.detail}")
    a.rep.counts = counts_msg(counts, parts)
    if not grasps:
        if counts.collision_free and not r.free_hand:
            raise GenomError("gp::unreachable", f"no collision-free robot configuration reaches "
                             f"the grasps: {counts.summary()}")
        raise GenomError("gp::no_grasp", f"{counts.summary()}" + (f" ({note})" if note else ""))
    if parts:
        note = "; ".join(x for x in (note, f"grasps on its components ({r.decomposition}, {parts} tried)") if x)
    a.rep.detail = note
    return robot, model, pose, objs, grasps, mu


def plan_grasp(a):
    robot, model, pose, objs, grasps, mu = _search(a, a.req.max_grasps or SET_SIZE)
    best = grasps[0]
    if a.req.plan_approach and not a.req.free_hand:  # the best grasp with an approach path
        start = inputs.current(a, robot)
        if not a.req.object_id:   # the request's object is an obstacle of the approach path
            objs.update(a.ids.world.extra([ObjectModelMsg(id="object", mesh=a.req.mesh, vertices=a.req.vertices,
                                                               triangles=a.req.triangles, pose=a.req.pose)]))
        best, res = motions.approach_path(
            lambda goal: a.ids.world.planners.get(robot, objs, start, goal, fingers=start[robot.finger_idx]),
            robot, start, grasps)
        a.rep.approach = path_msg(robot, res.path)
        a.write("path", a.rep.approach)
    best = with_linf(model, pose, best, mu)
    if best.configuration is not None:  # thesis 3.6: the fingers closed until contact
        best.configuration, _ = fingertip_placement.close(robot, best.configuration, model.mesh.vertices,
                                                          model.mesh.faces, pose)
    a.rep.grasp = grasp_msg(robot, a.req.object_id, best, a.req.free_hand)
    a.write("grasp", a.rep.grasp)
    return ETHER


def plan_grasp_set(a):
    robot, model, pose, objs, grasps, mu = _search(a, a.req.max_grasps or SET_SIZE)
    a.rep.grasps = [grasp_msg(robot, a.req.object_id, g, a.req.free_hand) for g in grasps]
    a.write("grasp", a.rep.grasps[0])
    return ETHER


def plan_path(a):
    r = a.req
    robot = load(r.end_effector or "gripper3")
    start = inputs.current(a, robot, r.start if r.start.name else None)
    goal = convert.configuration(robot, r.goal, start)
    for name, q in (("start", start), ("goal", goal)):
        bad = joint_state.limit_violations(robot, np.arange(len(q)), q)
        if bad:
            raise BadInput(f"{name} out of the joint limits: {bad}")
    objs = inputs.world(a, r.obstacles)
    planners, fingers, in_tool, ends = a.ids.world.planners, start[robot.finger_idx], None, None
    if r.holding:
        inputs.known(objs, r.holding)
        held = objs[r.holding]   # where ObjMod holds it, else where it is now relative to the tool
        in_tool = held.in_tool if held.in_tool is not None else np.linalg.inv(robot.frame_pose(start, "tool")) @ held.pose
        ends = planners.get(robot, {k: o for k, o in objs.items() if k != r.holding}, start, goal,
                            fingers=fingers).checker   # the end segments: the object rests on its support
    planner = planners.get(robot, objs, start, goal, r.holding, in_tool, fingers)
    goal, start_ends, goal_ends = motions.ends(robot, start, goal, r.depart, r.approach,
                                               r.lift or (motions.LIFT if r.holding else 0.0),
                                               preshaped=any(n in robot.finger_names for n in r.goal.name))
    res = path_planning.plan_with_ends(planner, start, goal, start_ends, goal_ends, ends,
                                       planner=r.planner or "rrt_connect", time_budget=r.time_budget or 5.0,
                                       seed=r.seed)
    a.rep.path = path_msg(robot, res.path)
    a.rep.planner, a.rep.seconds, a.rep.states = res.planner, res.seconds, len(res.path)
    a.rep.resolution, a.rep.length, a.rep.base_moves = res.resolution, res.length, res.base_moves
    a.write("path", a.rep.path)
    return ETHER


def stable_placements(a):
    r = a.req
    object_given(r)
    objs = inputs.world(a)
    model, _, _ = inputs.target(a, dict(objs), r.object_id)
    support = objs.get(r.support_id)
    if support is None:
        raise GenomError("gp::unknown_support", f"no support {r.support_id!r} (known: "
                         f"{sorted(k for k, o in objs.items() if o.fixed)})")
    others = [(o.bvh, o.transform()) for k, o in objs.items() if k not in (r.object_id, r.support_id)]
    xy = (r.near.x, r.near.y) if (r.near.x or r.near.y) else None
    placed = placements.free_placements(model.mesh, model.inertia.center, model.bvh, support.world_vertices(),
                                        xy, r.yaw, others, r.max_placements,
                                        stable=a.ids.placements.stable(model))
    if not placed:
        top, polygon = placements.support_top(support.world_vertices())
        x, y = xy or tuple(polygon.mean(0))
        raise GenomError("gp::no_placement", f"no stable placement of {r.object_id or 'the object'} on "
                         f"{r.support_id} at ({x:.3f}, {y:.3f})")
    a.rep.placements = placement_msgs(r.object_id, r.support_id, placed)
    return ETHER


def check_compatibility(a):
    r = a.req
    robot = load(r.grasp.end_effector or "gripper3")
    objs = inputs.world(a)
    inputs.known(objs, r.object_id)
    held = objs.pop(r.object_id)
    if not r.grasp.configuration.name:
        raise BadInput("the grasp has no robot configuration (plan it with free_hand false)")
    q_grasp = convert.configuration(robot, r.grasp.configuration)
    grasp_in_object = np.linalg.inv(held.pose) @ convert.pose_matrix(r.grasp.grasp_frame)
    scene = Scene(robot, [(k, o.solid, None, o.pose) for k, o in objs.items()],
                  attached=(r.object_id, held.bvh, None, np.linalg.inv(grasp_in_object)))
    start_base = inputs.current(a, robot)[robot.base_idx] if inputs.state(a) is not None else None
    target = convert.pose_matrix(r.target)
    picking = np.allclose(target, held.pose, atol=1e-6)    # where it rests: the hand comes in along its Z
    q, tool = placing_configuration(robot, scene, grasp_in_object, target, q_grasp[robot.finger_idx], seed=r.seed,
                                    start_base=start_base, approach=motions.APPROACH if picking else 0.0,
                                    depart=0.0 if picking else motions.DEPART)
    a.rep.tool_frame = convert.pose_msg(tool)
    if q is None:
        raise GenomError("gp::incompatible", f"no collision-free robot configuration holds "
                         f"{r.object_id} with this grasp at the target")
    a.rep.configuration = convert.joint_state(robot, q)
    return ETHER


def decompose(a):
    t0 = time.perf_counter()
    r = a.req
    model, _, _ = inputs.target(a, inputs.world(a), r.object_id)
    parts, a.rep.backend = decomposition.od_parts(model.mesh, r.method, r.axis, r.threshold)
    a.rep.parts, a.rep.volumes = meshes_msg(parts), [float(p.volume) for p in parts]
    a.rep.concavity = decomposition.concavity(model.mesh)
    a.rep.seconds = time.perf_counter() - t0
    return ETHER


def plan_double_grasp(a):
    r = a.req
    objs = inputs.world(a)
    model, _, pose = inputs.target(a, objs, r.object_id, r.pose)
    giver = load(r.end_effector or "gripper3")
    receiver = end_effector(r.second_end_effector or giver.end_effector)   # or the human hand (3.7.1)
    mu = r.friction or a.params.friction
    # to the human the grasps cannot be swapped (a robot cannot take the human hand's): both hands are
    # planned free of what surrounds the object where it rests, so that the giver's picks it there
    around = a.ids.world.obstacles(objs) if isinstance(receiver, HumanHand) and r.object_id else ()
    try:
        first, second, parts, tried, counts = plan_double(giver, receiver, model, pose, around, friction=mu,
                                                          seed=r.seed)
    except decomposition.DecompositionError as e:
        raise decomposition.DecompositionError(e.name, f"decomposing the object: {e.detail}")
    a.rep.pairs_tried, a.rep.counts = tried, counts_msg(counts)
    if first is None:
        raise GenomError("gp::no_double_grasp", too_small(model, giver, receiver) or f"no pair of components of "
                         f"{tried} gave two grasps with the hands apart: {counts.summary()}")
    a.rep.first = grasp_msg(giver, r.object_id, with_linf(model, pose, first, mu), True)
    a.rep.second = grasp_msg(receiver, r.object_id, with_linf(model, pose, second, mu), True)
    for msg, robot, g in ((a.rep.first, giver, first), (a.rep.second, receiver, second)):   # the hand's joints
        msg.configuration = JointState(name=list(robot.finger_names),
                                       position=[float(x) for x in finger_joints(robot, g.fingers)])
    a.rep.components = meshes_msg(parts)
    return ETHER


def regrasp(a):
    """RG_op (thesis 2.1.7): the manipulation graph of gp_node.regrasp, from where the object rests."""
    r = a.req
    objs = inputs.world(a)
    inputs.known(objs, r.object_id)
    held = objs.pop(r.object_id)
    supports = {k: o.world_vertices() for k, o in objs.items() if o.msg.support}
    if r.support_id and r.support_id not in supports:
        raise GenomError("gp::unknown_support", f"no support {r.support_id!r} (known: {sorted(supports)})")
    robot = load(r.end_effector or "gripper3")
    model, _ = a.ids.world.model(held)
    graph = a.ids.graphs.get(robot, model, held, objs, r.seed)
    p = r.target.position
    target = convert.pose_matrix(r.target) if (p.x or p.y or p.z) else None
    near = (r.near.x, r.near.y) if (r.near.x or r.near.y) else None
    try:
        steps, counts = rg.plan(graph, held.pose, supports, target, r.support_id, near, r.time_budget,
                                inputs.base(a, robot))
    except rg.NoRegrasp as e:
        regrasp_counts(a.rep, e.counts)
        raise GenomError(e.name, e.detail) from None
    except ValueError as e:
        raise BadInput(str(e)) from None
    regrasp_counts(a.rep, counts)
    a.rep.steps = step_msgs(robot, r.object_id, steps)
    a.rep.detail = f"{len(steps)} steps ({len(steps) - 1} re-placements): {counts.summary()}"
    return ETHER
