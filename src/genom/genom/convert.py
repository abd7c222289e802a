"""The one message-conversion layer of the nodes: ROS messages to and from the numpy arrays of
the plain functions (imap_core, imap_robots, the planners).

    mesh_arrays / mesh_msg        shape_msgs/Mesh <-> (V, 3) vertices, (F, 3) triangles
    flat_mesh / mesh_of           the flat `float64[] vertices`, `uint32[] triangles` fields (issue 17)
    pose_matrix / pose_msg        geometry_msgs/Pose <-> 4x4 pose
    points / point_msgs / vector_msgs  geometry_msgs/Point[] <-> (N, 3); Vector3[] from (N, 3)
    configuration / joint_state   sensor_msgs/JointState <-> a robot's whole configuration
    stamp / seconds               builtin_interfaces/Time <-> seconds
"""
from __future__ import annotations

import array

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Vector3
from sensor_msgs.msg import JointState
from shape_msgs.msg import Mesh, MeshTriangle

from imap_core import poses


def mesh_arrays(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[p.x, p.y, p.z] for p in mesh.vertices], dtype=float).reshape(-1, 3)
    f = np.array([t.vertex_indices for t in mesh.triangles], dtype=np.int64).reshape(-1, 3)
    return v, f


def mesh_msg(vertices, faces) -> Mesh:
    return Mesh(vertices=point_msgs(vertices),
                triangles=[MeshTriangle(vertex_indices=[int(i) for i in t]) for t in faces])


def flat_mesh(vertices, faces) -> tuple[array.array, array.array]:
    """A mesh as the values of flat `float64[] vertices` and `uint32[] triangles` fields: array.array
    made from the bytes (rclpy copies them in one go; a list or numpy array is walked per element,
    and a shape_msgs/Mesh costs a Python object per point: ~80 ms to build for 8k points)."""
    return (array.array("d", np.ascontiguousarray(vertices, np.float64).tobytes()),
            array.array("I", np.ascontiguousarray(faces, np.uint32).tobytes()))


def has_flat_mesh(msg) -> bool:
    return len(getattr(msg, "vertices", ())) > 0 or len(getattr(msg, "triangles", ())) > 0


def mesh_of(msg, field: str = "mesh") -> tuple[np.ndarray, np.ndarray]:
    """A message's mesh as arrays: its flat `vertices`/`triangles` fields when it has them (read
    without a copy), else its shape_msgs/Mesh `field`. ValueError for flat fields that are not
    triples."""
    if not has_flat_mesh(msg):
        return mesh_arrays(getattr(msg, field))
    v, t = np.asarray(msg.vertices, dtype=np.float64), np.asarray(msg.triangles, dtype=np.int64)
    if len(v) % 3 or len(t) % 3:
        raise ValueError(f"flat mesh: {len(v)} vertex coordinates and {len(t)} triangle indices "
                         "(each a multiple of 3)")
    return v.reshape(-1, 3), t.reshape(-1, 3)


def pose_matrix(pose: Pose) -> np.ndarray:
    """The 4x4 pose (an all-zero quaternion, a default message, is the identity)."""
    p, q = pose.position, pose.orientation
    return poses.matrix((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))


def pose_msg(m: np.ndarray) -> Pose:
    (px, py, pz), (x, y, z, w) = poses.position_quaternion(m)
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = float(px), float(py), float(pz)
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (
        float(x), float(y), float(z), float(w))
    return pose


def quaternion(pose: Pose) -> np.ndarray:
    q = pose.orientation
    return np.array([q.x, q.y, q.z, q.w], dtype=float)


def points(msgs) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in msgs], dtype=float).reshape(-1, 3)


def point_msgs(array) -> list[Point]:
    return [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in np.asarray(array, float).reshape(-1, 3)]


def vector_msgs(array) -> list[Vector3]:
    return [Vector3(x=float(a), y=float(b), z=float(c)) for a, b, c in np.asarray(array, float).reshape(-1, 3)]


def stamp(seconds: float) -> Time:
    sec = int(np.floor(seconds))
    return Time(sec=sec, nanosec=int(round((seconds - sec) * 1e9)) % 1_000_000_000)


def seconds(t: Time) -> float:
    return t.sec + t.nanosec * 1e-9


def joint_state(robot, q, qd=None, t: float | None = None) -> JointState:
    """A whole-robot configuration (names: base_x, base_y, base_theta, j1..j6, fingers)."""
    msg = JointState(name=list(robot.names), position=[float(x) for x in q])
    if qd is not None:
        msg.velocity = [float(x) for x in qd]
    if t is not None:
        msg.header.stamp = stamp(t)
    return msg


def configuration(robot, msg: JointState, base=None) -> np.ndarray:
    """A full configuration: `base` (or the robot's neutral) with the message's joints set
    (ValueError, or imap_robots' UnknownJoint, for a message that does not fit the robot)."""
    from imap_robots.joint_state import indices

    q = robot.neutral() if base is None else np.array(base, dtype=float)
    if len(msg.position) != len(msg.name):
        raise ValueError(f"{len(msg.name)} names but {len(msg.position)} positions")
    q[indices(robot, list(msg.name))] = msg.position
    return q


def known_configuration(robot, state: JointState) -> np.ndarray:
    """`configuration` of a robot state poster, the joints this robot lacks ignored (the base and
    arm of a state that also names another hand's fingers, say)."""
    keep = [i for i, n in enumerate(state.name) if n in robot.index and i < len(state.position)]
    return configuration(robot, JointState(name=[state.name[i] for i in keep],
                                           position=[state.position[i] for i in keep]))
