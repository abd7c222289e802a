"""The robot in rerun: each collision geometry of the project's model (boxes, cylinders, spheres)
as a static mesh, placed over time by pinocchio's forward kinematics of recorded configurations."""
from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import rerun as rr
import trimesh

from imap_robots import load
from imap_robots import params as P

COLOUR = (150, 160, 175)
SHAPES = {
    coal.Box: lambda g: trimesh.creation.box(extents=2.0 * np.asarray(g.halfSide)),
    coal.Cylinder: lambda g: trimesh.creation.cylinder(radius=g.radius, height=2.0 * g.halfLength),
    coal.Sphere: lambda g: trimesh.creation.icosphere(subdivisions=2, radius=g.radius),
}


def for_joints(names):
    """The robot model (the end effector) that has every joint of `names`."""
    for robot in map(load, P.END_EFFECTORS):
        if set(names) <= set(robot.names):
            return robot
    raise ValueError(f"no robot model has the joints {list(names)}")


def placements(robot, qs) -> np.ndarray:
    """(N, G, 4, 4): every collision geometry in the world at each of the N configurations."""
    data = robot.data()
    out = np.empty((len(qs), len(robot.geom.geometryObjects), 4, 4))
    for k, q in enumerate(qs):
        pin.updateGeometryPlacements(robot.model, data.model, robot.geom, data.geom, q)
        out[k] = [m.homogeneous for m in data.geom.oMg]
    return out


def frame_poses(robot, qs, frame: str = "tool") -> np.ndarray:
    """(N, 4, 4): `frame` in the world at each configuration."""
    data = robot.data()
    return np.array([robot.frame_pose(q, frame, data) for q in qs]).reshape(-1, 4, 4)


def frame_positions(robot, qs, frame: str = "tool") -> np.ndarray:
    """(N, 3): where `frame` is at each configuration."""
    return frame_poses(robot, qs, frame)[:, :3, 3]


def log(rec: rr.RecordingStream, robot, times: rr.TimeColumn, qs, root: str = "world/robot") -> None:
    """The geometries once (static meshes), then their transforms at every configuration."""
    poses = placements(robot, qs)
    for i, g in enumerate(robot.geom.geometryObjects):
        mesh = SHAPES[type(g.geometry)](g.geometry)
        path = f"{root}/{g.name}"
        rec.log(path, rr.Mesh3D(vertex_positions=mesh.vertices, triangle_indices=mesh.faces,
                                vertex_normals=mesh.vertex_normals, albedo_factor=COLOUR), static=True)
        rec.send_columns(path, indexes=[times], columns=rr.Transform3D.columns(
            translation=poses[:, i, :3, 3], mat3x3=poses[:, i, :3, :3]))
