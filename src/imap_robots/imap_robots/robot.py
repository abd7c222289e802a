"""The robot model: pinocchio kinematics + coal collision geometry, built once per end effector.

As in pinocchio, `Robot` is the immutable description (model, geometry, collision pairs with
adjacent links removed, names and limits) and `robot.data()` the per-query scratch space.
Configurations are arrays in `robot.names` order: base_x, base_y, base_theta, j1..j6, fingers.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin

from . import params as P
from . import pa10_ik
from .urdf import robot_urdf


@dataclass
class RobotData:
    model: pin.Data
    geom: pin.GeometryData


class Robot:
    def __init__(self, end_effector: str = "gripper3"):
        self.end_effector = end_effector
        self.urdf = robot_urdf(end_effector)
        self.model = pin.buildModelFromXML(self.urdf)
        self.geom = pin.buildGeomFromUrdfString(self.model, self.urdf, pin.COLLISION)
        self.names = tuple(self.model.names[1:])
        assert self.model.nq == len(self.names), "every joint must be one-dimensional"
        self.index = {n: i for i, n in enumerate(self.names)}
        self.base_idx = np.array([self.index[n] for n in P.BASE_JOINTS])
        self.arm_idx = np.array([self.index[n] for n in P.ARM_JOINTS])
        fingers = P.GRIPPER3_JOINTS if end_effector == "gripper3" else P.BARRETT_JOINTS
        self.finger_names = fingers
        self.finger_idx = np.array([self.index[n] for n in fingers])
        self.lower = np.array(self.model.lowerPositionLimit)
        self.upper = np.array(self.model.upperPositionLimit)
        self.speed = np.array(self.model.velocityLimit)
        # speed and acceleration limits the robot moves within (qarm) and plans with (xarm)
        self.vmax = self.speed.copy()
        self.vmax[self.base_idx] = (P.BASE_SPEED[0], P.BASE_SPEED[0], P.BASE_SPEED[1])
        self.amax = 2.0 * self.vmax
        self.amax[self.arm_idx] = P.ARM_ACCEL
        self.amax[self.base_idx] = (P.BASE_ACCEL[0], P.BASE_ACCEL[0], P.BASE_ACCEL[1])
        self.tool_frame = self.model.getFrameId("tool")
        self.flange_frame = self.model.getFrameId("flange")
        self.arm_base_frame = self.model.getFrameId("arm_base")
        self._add_self_collision_pairs()
        data = self.data()
        q0 = self.neutral()
        pin.framesForwardKinematics(self.model, data.model, q0)
        # fixed transforms used by the analytic IK: base_link -> arm_base, flange -> tool
        base_link = self.model.getFrameId("base_link")
        self.base_to_arm = (data.model.oMf[base_link].inverse() * data.model.oMf[self.arm_base_frame]).homogeneous
        self.flange_to_tool = (data.model.oMf[self.flange_frame].inverse() * data.model.oMf[self.tool_frame]).homogeneous

    # description -------------------------------------------------------------------------------
    def _add_self_collision_pairs(self):
        """Pairs of geometries on different joints that are not parent and child; the end
        effector (last arm joint and the finger joints) is one unit whose parts never count."""
        parent = self.model.parents
        hand = {self.model.getJointId(n) for n in self.finger_names + (P.ARM_JOINTS[-1],)}
        gobj = self.geom.geometryObjects
        for i in range(len(gobj)):
            for k in range(i + 1, len(gobj)):
                a, b = gobj[i].parentJoint, gobj[k].parentJoint
                if a == b or parent[a] == b or parent[b] == a or (a in hand and b in hand):
                    continue
                self.geom.addCollisionPair(pin.CollisionPair(i, k))

    def data(self) -> RobotData:
        return RobotData(self.model.createData(), pin.GeometryData(self.geom))

    def scratch(self) -> RobotData:
        """The calling thread's own data, made once (pinocchio's rule: describe once, scratch data per
        query): for the queries given no data (a new one costs ~0.6 ms, more than a kinematics query)."""
        local = self.__dict__.setdefault("_threads", threading.local())
        if not hasattr(local, "data"):
            local.data = self.data()
        return local.data

    def neutral(self) -> np.ndarray:
        """Arm folded, tool ahead of the base and pointing down, fingers open, base at the origin."""
        q = np.zeros(self.model.nq)
        q[self.arm_idx] = (0.0, 0.5, -2.0, 0.0, -1.0, 0.0)
        q[self.finger_idx] = self.open_fingers()
        return q

    def open_fingers(self) -> np.ndarray:
        if self.end_effector == "gripper3":
            return np.full(2, P.GRIPPER3_STROKE[1])
        return self.barrett_joints(spread=0.0, inner=np.zeros(3))

    @staticmethod
    def barrett_joints(spread: float, inner) -> np.ndarray:
        """Barrett hand DOF (spread, three inner angles) -> the 8 joints, outer ones coupled."""
        inner = np.asarray(inner, dtype=float)
        outer = P.BH_OUTER_OFFSET + P.BH_TAU * inner
        return np.array([spread, spread, inner[0], outer[0], inner[1], outer[1], inner[2], outer[2]])

    # queries -----------------------------------------------------------------------------------
    def within_limits(self, q, tol: float = 1e-9) -> np.ndarray:
        q = np.atleast_2d(q)
        return np.all((q >= self.lower - tol) & (q <= self.upper + tol), axis=-1)

    def frame_pose(self, q, frame: str | int = "tool", data: RobotData | None = None) -> np.ndarray:
        data = data or self.scratch()
        fid = self.model.getFrameId(frame) if isinstance(frame, str) else frame
        pin.framesForwardKinematics(self.model, data.model, np.asarray(q, dtype=float))
        return data.model.oMf[fid].homogeneous.copy()

    def base_pose(self, base_xytheta) -> np.ndarray:
        x, y, th = base_xytheta
        c, s = np.cos(th), np.sin(th)
        return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def arm_ik(self, tool_pose: np.ndarray, base_xytheta, seed_arm=None) -> np.ndarray:
        """Arm joints placing the tool at `tool_pose` (world, 4x4 or N x 4 x 4) from a base pose.

        The analytic PA10 solution nearest `seed_arm`; NaN rows where the pose is unreachable."""
        world_to_arm = np.linalg.inv(self.base_pose(base_xytheta) @ self.base_to_arm)
        flange = world_to_arm @ np.asarray(tool_pose, dtype=float) @ np.linalg.inv(self.flange_to_tool)
        return pa10_ik.solve(flange, seed_arm)

    def collisions(self, q, data: RobotData | None = None, stop_at_first: bool = True):
        """Self-collisions of configuration q: list of (link a, link b) in collision."""
        from .collision import colliding_pairs

        data = data or self.scratch()
        return colliding_pairs(self.model, data.model, self.geom, data.geom, q, stop_at_first)

    def random_configuration(self, rng: np.random.Generator, base_box: float = 2.0) -> np.ndarray:
        lo, hi = self.lower.copy(), self.upper.copy()
        lo[self.base_idx[:2]], hi[self.base_idx[:2]] = -base_box, base_box
        lo[self.base_idx[2]], hi[self.base_idx[2]] = -np.pi, np.pi
        return rng.uniform(lo, hi)


@lru_cache(maxsize=None)
def load(end_effector: str = "gripper3") -> Robot:
    """The shared, immutable model of the robot with `end_effector` (built once per process)."""
    if end_effector not in P.END_EFFECTORS:
        raise ValueError(f"unknown end effector {end_effector!r} (one of {P.END_EFFECTORS})")
    return Robot(end_effector)
