"""shape_msgs/Mesh and geometry_msgs/Pose to and from numpy arrays."""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point, Pose
from scipy.spatial.transform import Rotation
from shape_msgs.msg import Mesh, MeshTriangle


def to_arrays(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[p.x, p.y, p.z] for p in mesh.vertices], dtype=float).reshape(-1, 3)
    f = np.array([t.vertex_indices for t in mesh.triangles], dtype=np.int64).reshape(-1, 3)
    return v, f


def from_arrays(vertices, faces) -> Mesh:
    return Mesh(vertices=[Point(x=float(a), y=float(b), z=float(c)) for a, b, c in vertices],
                triangles=[MeshTriangle(vertex_indices=[int(i) for i in t]) for t in faces])


def pose_matrix(pose: Pose) -> np.ndarray:
    q = pose.orientation
    quat = np.array([q.x, q.y, q.z, q.w], dtype=float)
    if not np.any(quat):
        quat = np.array([0.0, 0.0, 0.0, 1.0])  # an all-zero quaternion (a default message): identity
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(quat / np.linalg.norm(quat)).as_matrix()
    m[:3, 3] = (pose.position.x, pose.position.y, pose.position.z)
    return m


def matrix_pose(m: np.ndarray) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in m[:3, 3])
    x, y, z, w = Rotation.from_matrix(m[:3, :3]).as_quat()
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (
        float(x), float(y), float(z), float(w))
    return pose
