"""gP's request validators on what the fuzz test sent (issue 14): a grasp or a goal whose joint state
does not fit the robot is genom::bad_input before any work, never an internal error."""
from types import SimpleNamespace

import pytest
from sensor_msgs.msg import JointState

from genom import BadInput
from gp_node import checks, exchange_op
from imap_interfaces.srv import CheckCompatibility, ExchangeConfigurations, PlanPath


def _c(req):
    return SimpleNamespace(req=req, params=SimpleNamespace(qarm="qarm", qarm2="qarm2"), read=lambda *_: None)


@pytest.mark.parametrize("state, says", [
    (JointState(name=["j1", "j2", "j3", "j4", "j5", "j6", "finger_a", "finger_b"]), "8 joint names but 0 positions"),
    (JointState(name=["j1", "j1"], position=[0.1, 0.2]), "named twice"),
    (JointState(name=["j1", "elbow"], position=[0.1, 0.2]), "unknown joints 'elbow'"),
])
def test_a_joint_state_that_does_not_fit_the_robot_is_bad_input(state, says):
    ct = CheckCompatibility.Request(object_id="can")
    ct.grasp.configuration = state
    with pytest.raises(BadInput, match=says):
        checks.check_compatibility(_c(ct))
    path = PlanPath.Request(goal=state)
    with pytest.raises(BadInput, match=says):
        checks.check_path(_c(path))
    ec = ExchangeConfigurations.Request(object_id="can")
    ec.first.configuration = state
    with pytest.raises(BadInput, match=says):
        exchange_op.check(_c(ec))


def test_a_fitting_grasp_configuration_passes():
    ct = CheckCompatibility.Request(object_id="can")
    ct.grasp.configuration = JointState(name=["finger_a", "finger_b"], position=[0.04, 0.04])
    checks.check_compatibility(_c(ct))
    checks.joint_state(JointState(), "barrett", "empty")          # nothing given: the planner's defaults


def test_a_pose_far_outside_the_workspace_or_not_a_rotation_is_bad_input():
    """The fuzz test's plan_double_grasp of a 5 cm tetrahedron at z = -3.8e16 m ran for minutes: at that
    distance the millimetres of a grasp are lost to rounding."""
    from geometry_msgs.msg import Point, Pose, Quaternion
    from imap_interfaces.srv import PlanDoubleGrasp, PlanGrasp
    from shape_msgs.msg import Mesh, MeshTriangle

    tet = Mesh(vertices=[Point(), Point(x=0.05), Point(y=0.05), Point(z=0.05)],
               triangles=[MeshTriangle(vertex_indices=t) for t in ([0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3])])
    far = Pose(position=Point(z=-3.77e16), orientation=Quaternion(w=1.0))
    with pytest.raises(BadInput, match="outside the workspace"):
        checks.check_double(_c(PlanDoubleGrasp.Request(mesh=tet, pose=far, end_effector="barrett")))
    skew = Pose(position=Point(x=1.0), orientation=Quaternion(x=1e-200, w=1e-200))
    with pytest.raises(BadInput, match="not a unit quaternion"):
        checks.check(_c(PlanGrasp.Request(mesh=tet, pose=skew)))
    checks.check(_c(PlanGrasp.Request(mesh=tet, pose=Pose(position=Point(x=1.0)))))   # zero quaternion: identity
    by_id = PlanGrasp.Request(object_id="soup_can", pose=far)    # the pose of an object by id is ObjMod's
    checks.check(_c(by_id))
    ct = CheckCompatibility.Request(object_id="can", target=far)
    with pytest.raises(BadInput, match="target: position"):
        checks.check_compatibility(_c(ct))
