"""A collision scene: the robot's geometry model plus fixed obstacles (meshes), checked with coal
through pinocchio's computeCollisions. Built once per scene; each query gets its own data.

The robot is shared and immutable; the scene keeps its own copy of the geometry model with the
obstacles attached to the universe and the robot-obstacle pairs added. Pairs can be left out per
obstacle (e.g. the fingertips and the object they grasp). A held object can be attached to the
tool (the grasp as a kinematic constraint, thesis 2.3.1): it moves with the hand, and counts against
the obstacles and the rest of the robot but not against the hand holding it.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from . import collision


class Scene:
    def __init__(self, robot, obstacles=(), skip=None, attached=None):
        """obstacles: (name, vertices, faces, 4x4 pose; a convex mesh is a solid), or (name, coal geometry, None, pose) for a
        geometry built already; skip: {name: robot joint names whose geometries never count
        against that obstacle}; attached: (name, vertices, faces, 4x4 pose in the tool frame), or (name, coal
        geometry, None, pose in the tool frame)."""
        self.robot = robot
        self.geom = robot.geom.copy()
        robot_ids = list(range(len(robot.geom.geometryObjects)))
        self.obstacle_ids = {}
        skip = skip or {}
        self.attached_id = None
        if attached is not None:
            name, v, f, in_tool = attached
            frame = robot.model.frames[robot.tool_frame]
            placement = frame.placement * pin.SE3(np.asarray(in_tool, float))
            shape = v if f is None else collision.held_bvh(v, f)
            obj = pin.GeometryObject(f"held:{name}", frame.parentJoint, robot.tool_frame, placement, shape)
            self.attached_id = self.geom.addGeometryObject(obj)
            hand = {robot.model.getJointId(j) for j in robot.finger_names + ("j6",)}
            for rid in robot_ids:
                if robot.geom.geometryObjects[rid].parentJoint not in hand:
                    self.geom.addCollisionPair(pin.CollisionPair(rid, self.attached_id))
            robot_ids.append(self.attached_id)
        for name, v, f, pose in obstacles:
            shape = v if f is None else collision.solid(v, f)
            obj = pin.GeometryObject(f"obstacle:{name}", 0, 0, pin.SE3(np.asarray(pose, float)), shape)
            gid = self.geom.addGeometryObject(obj)
            self.obstacle_ids[name] = gid
            skipped = {robot.model.getJointId(j) for j in skip.get(name, ())}
            for rid in robot_ids:
                if self.geom.geometryObjects[rid].parentJoint not in skipped:
                    self.geom.addCollisionPair(pin.CollisionPair(rid, gid))

    def data(self):
        return self.robot.model.createData(), pin.GeometryData(self.geom)

    def collisions(self, q, data=None, stop_at_first: bool = True):
        """(robot geometry, other geometry) names of the colliding pairs at configuration q."""
        mdata, gdata = data or self.data()
        return collision.colliding_pairs(self.robot.model, mdata, self.geom, gdata, q, stop_at_first)

    def free(self, q, data=None) -> bool:
        return not self.collisions(q, data)
