"""Messages to and from dicts (the CLI's YAML), and the kit's finiteness check."""
import math

import pytest
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from genom.msgconv import from_dict, from_yaml, non_finite_fields, to_dict, to_yaml
from imap_interfaces.msg import GenomState


def test_nested_messages_and_arrays_round_trip():
    values = {"joint_names": ["a", "b"],
              "points": [{"positions": [1.0, 2.0], "time_from_start": {"sec": 1, "nanosec": 5}},
                         {"positions": [3, 4], "velocities": [0.5, 0.5]}]}
    traj = from_dict(JointTrajectory, values)
    assert traj.points[1].positions.tolist() == [3.0, 4.0]
    assert traj.points[0].time_from_start.nanosec == 5
    back = to_dict(traj)
    assert back["points"][1]["velocities"] == [0.5, 0.5]
    assert from_yaml(JointTrajectory, to_yaml(traj)) == traj


def test_unknown_field_and_wrong_type_are_refused():
    with pytest.raises(ValueError, match="no field 'nmae'"):
        from_dict(JointState, {"nmae": ["x"]})
    with pytest.raises(ValueError, match="expected a list"):
        from_dict(JointState, {"position": 3.0})
    with pytest.raises(ValueError, match="not a valid"):
        from_dict(GenomState, {"activities": [{"id": 1.5}]})


def test_non_finite_fields_are_found_at_any_depth():
    traj = from_dict(JointTrajectory, {"points": [{"positions": [0.0]}, {"positions": [math.nan]}]})
    assert non_finite_fields(traj) == ["points[1].positions"]
    js = JointState(position=[0.0, math.inf])
    assert non_finite_fields(js) == ["position"]
    assert non_finite_fields(JointState(position=[1.0])) == []
