"""A collision scene: the robot's geometry model plus fixed obstacles (meshes), checked with coal
through pinocchio's computeCollisions. Built once per scene; each query gets its own data.

The robot is shared and immutable; the scene keeps its own copy of the geometry model with the
obstacles attached to the universe and the robot-obstacle pairs added. Pairs can be left out per
obstacle (e.g. the fingertips and the object they grasp).
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from . import collision


class Scene:
    def __init__(self, robot, obstacles=(), skip=None):
        """obstacles: (name, vertices, faces, 4x4 pose), or (name, coal geometry, None, pose) for a
        geometry built already; skip: {name: robot joint names whose geometries never count
        against that obstacle}."""
        self.robot = robot
        self.geom = robot.geom.copy()
        robot_ids = range(len(robot.geom.geometryObjects))
        self.obstacle_ids = {}
        skip = skip or {}
        for name, v, f, pose in obstacles:
            shape = v if f is None else collision.mesh_bvh(v, f)
            obj = pin.GeometryObject(f"obstacle:{name}", 0, 0, pin.SE3(np.asarray(pose, float)), shape)
            gid = self.geom.addGeometryObject(obj)
            self.obstacle_ids[name] = gid
            skipped = {robot.model.getJointId(j) for j in skip.get(name, ())}
            for rid in robot_ids:
                if robot.geom.geometryObjects[rid].parentJoint not in skipped:
                    self.geom.addCollisionPair(pin.CollisionPair(rid, gid))

    def data(self):
        return self.robot.model.createData(), pin.GeometryData(self.geom)

    def collisions(self, q, data=None, stop_at_first: bool = True):
        """(robot geometry, other geometry) names of the colliding pairs at configuration q."""
        mdata, gdata = data or self.data()
        return collision.colliding_pairs(self.robot.model, mdata, self.geom, gdata, q, stop_at_first)

    def free(self, q, data=None) -> bool:
        return not self.collisions(q, data)
