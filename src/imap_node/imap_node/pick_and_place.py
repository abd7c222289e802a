"""The pick-and-place machine (thesis 2.3, Fig. 2.3) as a table of stages, and the task's data.

When no grasp of SG_op's set is compatible with the target, RG_op (2.1.7) gives a manipulation path:
each step but the last is executed by the `rg_` rows (pick where the object is, put it down at the
step's intermediate placement, let go); the last step's grasp, compatible with the goal, is then the
only grasp of the final pick-and-place (`compatibility`, ...).

Each row's request is built from the task's data (`Task`) and its reply's useful part written back
into it. A failure after the object is attached takes the recovery branch (`put_back...`, issue 12):
the object is placed on a stable placement of the nearest support the arm can reach, or at its start
pose, released and left; the task then ends with its first failure and says where the object is.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from geometry_msgs.msg import Pose
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from imap_interfaces.msg import Grasp, ManipulationStep, Objects
from imap_interfaces.srv import (Attach, CheckCompatibility, Close, Detach, Open, PlanGraspSet, PlanPath,
                                 Regrasp, StablePlacements, Stop, TrackPath)
from genom import GenomError
from genom.convert import quaternion
from imap_core.poses import quaternion_angle

from .put_back import (_check_spot, _nearest_support, _next_spot, _put_back_placements, _spots, _start_pose,
                       _yaw)
from .stages import Row

APPROACH = 0.08        # m: pre-grasp distance along the tool's Z
SLIDE_IN = 0.15        # m: a held object slid in along the tool's Z (out past a shelf's front, tool tilted)
RETREAT = 0.08
GRASP_SET = 10         # grasps asked of SG_op
INTENSITY = 0.5        # fingm squeeze
HOME_ARM = (0.0, 0.5, -2.0, 0.0, -1.0, 0.0)   # the folded arm (imap_robots Robot.neutral)
# deadlines (s): planning gets its time budget and a margin (a loaded machine); the rest a few seconds
GRASP_BUDGET, PATH_BUDGET, REGRASP_BUDGET, PLAN_MARGIN = 60.0, 5.0, 120.0, 30.0
RETRY = 3   # x PATH_BUDGET: the transfer's second try (transfer_again)
CHECK, HAND, WORLD, TIMING, HALT = 30.0, 30.0, 10.0, 30.0, 15.0


@dataclass
class Task:
    """A pick-and-place's data: the request, then what each operator returned."""

    object_id: str
    end_effector: str
    seed: int
    support_id: str
    target: Pose                       # the goal pose: the request's, or SP_op's placement chosen
    start: Pose                        # the object's pose when the task began (ObjMod)
    world: Objects = field(default_factory=Objects)   # /objmod/objects, refreshed every period
    grasps: list[Grasp] = field(default_factory=list)   # SG_op's ranked set
    k: int = 0                         # the grasp tried
    picked: Pose | None = None         # the object's pose the grasps were planned at (None: start)
    steps: list[ManipulationStep] = field(default_factory=list)   # RG_op's manipulation path
    s: int = 0                         # the regrasp step next executed
    regrasped: bool = False            # RG_op was asked (once per task)
    placing: JointState | None = None  # CT_op: the robot holding the object at the target
    path: JointTrajectory | None = None   # the last PP_op path, executed by the next xarm row
    attached: bool = False             # the object was attached (a failure then says where it is)
    held: bool = False                 # attached and not detached since (ObjMod's replies: its poster may lag)
    failure: tuple[str, str] | None = None   # the first failure (exception, detail)
    tried: list[str] = field(default_factory=list)   # put back: the supports tried
    spots: list[Pose] = field(default_factory=list)  # put back: placements to try, in order
    j: int = 0                         # put back: the placement tried
    put_on: str = ""                   # put back: where it goes

    def obj(self):
        """The task's object in ObjMod's world (imap::world_model once it is gone: a scene loaded meanwhile)."""
        found = next((o for o in self.world.objects if o.id == self.object_id), None)
        if found is None:
            raise GenomError("imap::world_model", f"{self.object_id} is no longer in ObjMod's world "
                             f"({', '.join(o.id for o in self.world.objects)})")
        return found

    def whereabouts(self) -> str:
        """Where the object is now (ObjMod), after a failure."""
        p = self.obj().pose.position
        if self.held:
            return f"{self.object_id} is held by the {self.end_effector} (attached in ObjMod)"
        on = f" on {self.put_on}" if self.put_on else ""
        return f"{self.object_id} rests{on} at ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}), released"


# requests and what the replies give ------------------------------------------------------------------
def _turn(p, q) -> float:
    """The rotation angle between two poses' orientations."""
    return quaternion_angle(quaternion(p), quaternion(q))


def _arm_and_base(config: JointState) -> JointState:
    """A configuration without its finger joints (the fingers stay as they are: fingm moves them)."""
    keep = [(n, p) for n, p in zip(config.name, config.position) if not n.startswith(("finger", "bh_"))]
    return JointState(name=[n for n, _ in keep], position=[p for _, p in keep])


def _placed(t, reply):   # thesis 2.3: placed as it was picked, when it can be
    t.target = min(reply.placements, key=lambda p: _turn(p.pose, t.start)).pose


def _next_grasp(t):
    t.k += 1
    if t.k < len(t.grasps):
        return True, f"grasp {t.k + 1} of {len(t.grasps)}"
    return False, f"none of the {len(t.grasps)} grasps is compatible with the target and reachable by a path"


def _path(t, reply):
    t.path = reply.path


def _plan(t, time_budget=PATH_BUDGET, robot: str = "", **fields):
    """PP_op's request for `robot` (an instance: "" is qarm)."""
    return PlanPath.Request(end_effector=t.end_effector, seed=t.seed, time_budget=time_budget, robot=robot, **fields)


def _home(t, robot: str = ""):
    return _plan(t, robot=robot, goal=JointState(name=[f"j{i}" for i in range(1, 7)], position=list(HOME_ARM)),
                 depart=RETREAT)


def _track(t):
    return TrackPath.Request(path=t.path, joint_space=True)


def _let_go(t, reply):
    t.held = False


def _placing(t, reply):
    t.placing = reply.configuration


def _transfer(t):
    return _plan(t, goal=_arm_and_base(t.placing), holding=t.object_id)


def _transfer_again(t):
    """The transfer once more, with another seed and RETRY x the budget: a hard query (a narrow way
    to the lowering's top) that one budget's RRT-Connect trees did not connect."""
    req = _transfer(t)
    req.seed, req.time_budget = t.seed + 1, RETRY * PATH_BUDGET
    return req


def _transfer_along(t):
    """The transfer ending with a straight tool motion along its Z (into a shelf) instead of lowering it."""
    return _plan(t, goal=_arm_and_base(t.placing), holding=t.object_id, approach=SLIDE_IN)


# regrasp (RG_op, thesis 2.1.7) ------------------------------------------------------------------------
def _may_regrasp(t):
    if t.regrasped:
        return False, "the last grasp of RG_op's manipulation path failed too"
    t.regrasped = True
    return True, "RG_op: through intermediate placements"


def _regrasp(t):
    return Regrasp.Request(object_id=t.object_id, target=t.target, support_id=t.support_id,
                           end_effector=t.end_effector, seed=t.seed, time_budget=REGRASP_BUDGET)


def _steps(t, reply):
    t.steps, t.s = list(reply.steps), 0


def _take_step(t, step, at):
    """The step's grasp, planned with the object at `at`, is the only one; its placement the target."""
    t.grasps, t.k, t.target, t.picked = [step.grasp], 0, step.placement, at
    t.placing = step.release_configuration


def _regrasp_step(t):
    """True while intermediate placements remain (all steps but the last)."""
    if t.s >= len(t.steps) - 1:
        return False, f"{max(len(t.steps) - 1, 0)} intermediate placement(s) done"
    step = t.steps[t.s]
    _take_step(t, step, t.steps[t.s - 1].placement if t.s else t.start)
    t.s += 1
    p = step.placement.position
    return True, (f"step {t.s} of {len(t.steps)}: put it on {step.support_id} at ({p.x:.3f}, {p.y:.3f}, "
                  f"{p.z:.3f}) and take it again")


def _regrasp_final(t):
    if not t.steps:
        return False, "RG_op gave no step"
    _take_step(t, t.steps[-1], t.steps[-2].placement if len(t.steps) > 1 else t.start)
    return True, f"step {len(t.steps)} of {len(t.steps)}: the grasp compatible with the goal"


def _planned(budget):
    return lambda t: budget + PLAN_MARGIN


def _fixed(seconds):
    return lambda t: seconds


def _motion(p: str, no_transit: str, after: str) -> tuple[Row, ...]:
    """Pick with grasps[k], carry to `placing`, let go, retreat (state names prefixed by `p`)."""
    return (
        Row(f"{p}transit", "PP_op", "/gp/plan_path", f"{p}approach", no_transit, "PP_op",   # fingers: pre-shape
            build=lambda t: _plan(t, goal=t.grasps[t.k].configuration, approach=APPROACH),
            take=_path, deadline=_planned(PATH_BUDGET)),
        Row(f"{p}approach", "xarm", "/xarm/track_path", f"{p}close", "!imap::execution_failed", "xarm", build=_track,
            deadline=_fixed(TIMING)),
        Row(f"{p}close", "fingm", "/fingm/close", f"{p}attach", "!imap::grasp_failed", "close",
            build=lambda t: Close.Request(object_id=t.object_id, intensity=INTENSITY), deadline=_fixed(HAND)),
        Row(f"{p}attach", "ObjMod", "/objmod/attach", f"{p}transfer", "!imap::world_model", "attach",
            build=lambda t: Attach.Request(id=t.object_id), take=lambda t, r: t.__dict__.update(attached=True, held=True),
            deadline=_fixed(WORLD)),
        Row(f"{p}transfer", "PP_op", "/gp/plan_path", f"{p}carry", f"{p}transfer_along", "PP_op", build=_transfer,
            take=_path, deadline=_planned(PATH_BUDGET)),
        Row(f"{p}transfer_along", "PP_op", "/gp/plan_path (in along the tool's Z)", f"{p}carry", f"{p}transfer_again",
            "PP_op", build=_transfer_along, take=_path, deadline=_planned(PATH_BUDGET)),
        Row(f"{p}transfer_again", "PP_op", "/gp/plan_path (again: another seed, RETRY x the budget)", f"{p}carry",
            "put_back", "PP_op", build=_transfer_again, take=_path, deadline=_planned(RETRY * PATH_BUDGET),
            fails="imap::no_path"),
        Row(f"{p}carry", "xarm", "/xarm/track_path", f"{p}open", "put_back", "xarm", build=_track,
            deadline=_fixed(TIMING), fails="imap::execution_failed"),
        Row(f"{p}open", "fingm", "/fingm/open", f"{p}detach", "!imap::execution_failed", "open",
            build=lambda t: Open.Request(), deadline=_fixed(HAND)),
        Row(f"{p}detach", "ObjMod", "/objmod/detach", f"{p}retreat", "!imap::world_model", "detach",   # let go there
            build=lambda t: Detach.Request(id=t.object_id), take=_let_go, deadline=_fixed(WORLD)),
        Row(f"{p}retreat", "PP_op", "/gp/plan_path", f"{p}leave", "!imap::no_path", "PP_op", build=_home, take=_path,
            deadline=_planned(PATH_BUDGET)),
        Row(f"{p}leave", "xarm", "/xarm/track_path", after, "!imap::execution_failed", "xarm", build=_track,
            deadline=_fixed(TIMING)),
    )


PICK_AND_PLACE = (
    Row("placements", "SP_op", "/gp/stable_placements", "grasps", "!imap::no_placement", "SP_op",
        build=lambda t: StablePlacements.Request(object_id=t.object_id, support_id=t.support_id,
                                                 near=t.target.position, yaw=_yaw(t.target), max_placements=5),
        take=_placed, deadline=_fixed(CHECK)),
    Row("grasps", "SG_op", "/gp/plan_grasp_set (OD_op: on its parts if none whole)", "compatibility",
        "!imap::no_grasp", "SG_op",   # OD_op within SG_op: its components when the whole gives none (Alg. 15)
        build=lambda t: PlanGraspSet.Request(object_id=t.object_id, end_effector=t.end_effector, seed=t.seed,
                                             max_grasps=GRASP_SET, decomposition="inertial_axes",
                                             time_budget=GRASP_BUDGET),
        take=lambda t, r: setattr(t, "grasps", list(r.grasps)), deadline=_planned(GRASP_BUDGET)),
    Row("compatibility", "CT_op", "/gp/check_compatibility", "transit", "next_grasp", "CT_op",
        build=lambda t: CheckCompatibility.Request(object_id=t.object_id, grasp=t.grasps[t.k], target=t.target,
                                                   seed=t.seed),
        take=_placing, deadline=_fixed(CHECK)),
    Row("next_grasp", "choose", "(next ranked grasp)", "compatibility", "may_regrasp", build=_next_grasp),
    Row("may_regrasp", "choose", "(RG_op not asked yet)", "regrasp", "!imap::needs_regrasp", build=_may_regrasp),
    Row("regrasp", "RG_op", "/gp/regrasp", "regrasp_step", "!imap::no_regrasp", "RG_op", build=_regrasp,
        take=_steps, deadline=_planned(REGRASP_BUDGET)),
    Row("regrasp_step", "choose", "(an intermediate placement left)", "rg_transit", "regrasp_final",
        build=_regrasp_step),
    Row("regrasp_final", "choose", "(RG_op's last grasp)", "compatibility", "!imap::no_regrasp",
        build=_regrasp_final),
    *_motion("rg_", "!imap::no_path", "regrasp_step"),
    *_motion("", "next_grasp", "done"),
    # a module lost or late, or an abort: stop the robot; holding the object (halt_held), put it back
    Row("halt", "qarm", "/qarm/stop", "failed", "failed", "stop", build=lambda t: Stop.Request(),
        deadline=_fixed(HALT)),
    Row("halt_held", "qarm", "/qarm/stop", "put_back", "failed", "stop", build=lambda t: Stop.Request(),
        deadline=_fixed(HALT)),
    # put back: the object is held and the task failed (issue 12)
    Row("put_back", "choose", "(the nearest support not tried)", "put_back_placements", "put_back_start",
        build=_nearest_support),
    Row("put_back_placements", "SP_op", "/gp/stable_placements", "put_back_check", "put_back", "SP_op",
        build=_put_back_placements, take=_spots, deadline=_fixed(CHECK)),
    Row("put_back_start", "choose", "(its start pose)", "put_back_check", "failed", build=_start_pose),
    Row("put_back_check", "CT_op", "/gp/check_compatibility", "put_back_transfer", "put_back_next", "CT_op",
        build=_check_spot, take=_placing, deadline=_fixed(CHECK)),
    Row("put_back_next", "choose", "(next placement)", "put_back_check", "put_back", build=_next_spot),
    Row("put_back_transfer", "PP_op", "/gp/plan_path", "put_back_carry", "put_back_next", "PP_op",
        build=_transfer, take=_path, deadline=_planned(PATH_BUDGET)),
    Row("put_back_carry", "xarm", "/xarm/track_path", "put_back_open", "failed", "xarm", build=_track,
        deadline=_fixed(TIMING)),
    Row("put_back_open", "fingm", "/fingm/open", "put_back_detach", "failed", "open", build=lambda t: Open.Request(),
        deadline=_fixed(HAND)),
    Row("put_back_detach", "ObjMod", "/objmod/detach", "put_back_retreat", "failed", "detach",
        build=lambda t: Detach.Request(id=t.object_id), take=_let_go, deadline=_fixed(WORLD)),
    Row("put_back_retreat", "PP_op", "/gp/plan_path", "put_back_leave", "put_back_away", "PP_op", build=_home,
        take=_path, deadline=_planned(PATH_BUDGET)),
    Row("put_back_away", "PP_op", "/gp/plan_path (no straight depart)", "put_back_leave", "failed", "PP_op",
        build=lambda t: _plan(t, goal=_home(t).goal), take=_path,
        deadline=_planned(PATH_BUDGET)),
    Row("put_back_leave", "xarm", "/xarm/track_path", "failed", "failed", "xarm", build=_track,
        deadline=_fixed(TIMING)),
)
