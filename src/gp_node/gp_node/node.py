"""gP: the grasp planner (thesis chapter 3, Fig. 5.4) as a GenoM module.

`imap list --gen gp` prints its declaration (the GenoM .gen text, rendered from `component`).
The thesis' operators: plan_grasp GP_op, plan_grasp_set SG_op, plan_path PP_op, stable_placements
SP_op, check_compatibility CT_op, decompose OD_op, plan_double_grasp IGP_op, regrasp RG_op.

Each activity waits (Pause, the kit's wait_poster) until ObjMod's poster holds the objects its
request names, then its codel (codels.py) converts the request to arrays (inputs.py; the world model, world.py,
builds each object's planning model and obstacle geometry, obstacles.py, once per (id, revision)),
makes one call of a plain function (planner, motions, path_planning, placements, compatibility,
decomposition, regrasp) and converts the result to the reply (msgs.py). The plain functions
raise imap_core's NamedError: the kit replies with it as it does with a GenomError (a name the
request `throws`).
"""
from __future__ import annotations

from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from genom import Activity, Component, Input, Poster, Task
from imap_core.friction import DEFAULT_FRICTION
from imap_interfaces.msg import Grasp, Objects
from imap_interfaces.srv import (CheckCompatibility, Decompose, ExchangeConfigurations, PlanDoubleGrasp, PlanGrasp,
                                 PlanGraspSet, PlanPath, Regrasp, StablePlacements)

from . import checks, exchange_op, inputs
from .checks import check, check_decompose, check_double, check_path, check_placements, check_regrasp
from .codels import (check_compatibility, decompose, init, plan_double_grasp, plan_grasp, plan_grasp_set, plan_path,
                     regrasp, stable_placements)


def _codels(plan, *fields):
    return {"start": inputs.waiting(*fields), "plan": plan}


component = Component(
    name="gp",
    parameters={"qarm": "qarm", "qarm2": "qarm2", "objmod": "objmod", "human": "human",   # robots.py
                "friction": DEFAULT_FRICTION},   # of the requests that give none
    init=init,
    inputs=[Input("objects", "/{objmod}/poses", Objects, at_start=True),
            Input("meshes", "/{objmod}/meshes", Objects, at_start=True),
            Input("state", "/{qarm}/state", JointState, at_start=True),
            Input("state2", "/{qarm2}/state", JointState, at_start=True),
            Input("human", "/{human}/pose", PoseStamped, at_start=True)],
    posters=[Poster("grasp", Grasp), Poster("path", JointTrajectory)],
    tasks=[Task("planner")],
    services=[
        Activity("plan_grasp", PlanGrasp, task="planner", validate=check,
                 throws=["no_robot_state", "unknown_object", "not_watertight", "degenerate_mesh", "no_grasp",
                         "unreachable", "no_partition", "no_path", "timeout"],
                 codels=_codels(plan_grasp, "object_id")),
        Activity("plan_grasp_set", PlanGraspSet, task="planner", validate=check,
                 throws=["unknown_object", "not_watertight", "degenerate_mesh", "no_grasp", "unreachable",
                         "no_partition", "timeout"],
                 codels=_codels(plan_grasp_set, "object_id")),
        Activity("plan_path", PlanPath, task="planner", validate=check_path,
                 throws=["no_robot_state", "unknown_object", "unknown_planner", "start_in_collision",
                         "goal_in_collision", "no_path"],
                 codels=_codels(plan_path, "holding")),
        Activity("stable_placements", StablePlacements, task="planner", validate=check_placements,
                 throws=["unknown_object", "unknown_support", "no_placement", "not_watertight",
                         "degenerate_mesh"],
                 codels=_codels(stable_placements, "object_id", "support_id")),
        Activity("check_compatibility", CheckCompatibility, task="planner", validate=checks.check_compatibility,
                 throws=["no_robot_state", "unknown_object", "incompatible", "not_watertight", "degenerate_mesh"],
                 codels=_codels(check_compatibility, "object_id")),
        Activity("plan_double_grasp", PlanDoubleGrasp, task="planner", validate=check_double,
                 throws=["unknown_object", "not_watertight", "degenerate_mesh", "no_double_grasp",
                         "no_partition", "timeout"],
                 codels=_codels(plan_double_grasp, "object_id")),
        Activity("exchange_configurations", ExchangeConfigurations, task="planner", validate=exchange_op.check,
                 throws=["unknown_object", "no_robot_state", "no_exchange", "not_watertight", "degenerate_mesh"],
                 codels=_codels(exchange_op.exchange_configurations, "object_id")),
        Activity("decompose", Decompose, task="planner", validate=check_decompose,
                 throws=["unknown_object", "not_watertight", "degenerate_mesh", "no_partition", "timeout"],
                 codels=_codels(decompose, "object_id")),
        Activity("regrasp", Regrasp, task="planner", validate=check_regrasp,
                 throws=["no_robot_state", "unknown_object", "unknown_support", "no_regrasp"],
                 codels=_codels(regrasp, "object_id", "support_id")),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)

