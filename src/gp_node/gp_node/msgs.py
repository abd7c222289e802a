"""gP's replies: the planners' arrays as imap_interfaces messages (genom.convert for the pieces)."""
from __future__ import annotations

from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from genom import convert
from imap_interfaces.msg import Grasp, GraspCounts, Placement


def grasp_msg(robot, obj_id, g, free_hand) -> Grasp:
    msg = Grasp(object_id=obj_id, end_effector=robot.end_effector, grasp_frame=convert.pose_msg(g.frame),
                contacts=convert.point_msgs(g.contacts), normals=convert.vector_msgs(g.normals),
                facets=[int(k) for k in g.faces], quality=g.quality, quality_l1=g.quality_l1,
                quality_linf=g.quality_linf, penalty=g.penalty, force_closure=True,
                quality_robust=g.quality_robust, quality_hold=g.quality_hold)
    if g.configuration is not None and not free_hand:
        msg.configuration = convert.joint_state(robot, g.configuration)
    return msg


def counts_msg(c, components: int = 0) -> GraspCounts:
    s = c.seconds
    return GraspCounts(generated=c.generated, within_stroke=c.within_stroke,
                       force_closure=c.force_closure, collision_free=c.collision_free,
                       reachable=c.reachable, seconds_generate=s.get("generate", 0.0),
                       seconds_force_closure=s.get("force_closure", 0.0),
                       seconds_quality=s.get("quality", 0.0), seconds_collision=s.get("collision", 0.0),
                       seconds_reach=s.get("reach", 0.0), seconds_total=s.get("total", 0.0),
                       components=components)


def path_msg(robot, path) -> JointTrajectory:
    return JointTrajectory(joint_names=list(robot.names),
                           points=[JointTrajectoryPoint(positions=[float(x) for x in q]) for q in path])


def placement_msgs(object_id, support_id, placed) -> list[Placement]:
    """SP_op's [(Placement, 4x4 pose)] as messages."""
    return [Placement(object_id=object_id, support_id=support_id, pose=convert.pose_msg(pose), face=p.face,
                      margin=p.margin) for p, pose in placed]


def meshes_msg(parts) -> list:
    return [convert.mesh_msg(p.vertices, p.faces) for p in parts]


def step_msgs(robot, object_id, steps) -> list:
    """RG_op's steps: each pick grasp (whole robot), where the object is put, the two configurations."""
    from imap_interfaces.msg import ManipulationStep

    from .regrasp import RELEASE_HEIGHT
    return [ManipulationStep(grasp=grasp_msg(robot, object_id, s.grasp, False), placement=convert.pose_msg(s.place.pose),
                             support_id=s.place.support,
                             grasp_configuration=convert.joint_state(robot, s.grasp.configuration),
                             release_configuration=convert.joint_state(robot, s.release),
                             release_height=RELEASE_HEIGHT) for s in steps]


def regrasp_counts(rep, c) -> None:
    rep.placements, rep.grasps, rep.nodes_explored, rep.nodes_valid = c.placements, c.grasps, c.explored, c.valid
    rep.nodes_checked, rep.edges, rep.seconds = c.checked, c.edges, c.seconds
