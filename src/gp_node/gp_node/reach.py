"""Collision filter and whole-robot reachability of a grasp (thesis 3.4.2, Alg. 7).

- hand: the end effector alone, fingers at the grasp, against the object (fingers opened by a
  small margin: they touch it by construction) and the obstacles;
- whole robot: base placements sampled in the grasp reachable zone around the mass centre (the
  arm base between the zone's minimal and maximal distance, the platform facing the object, side-on,
  or in between), the PA10's analytic IK to the grasp frame (batched over placements), and the
  collision check of the whole robot with the environment and the object.
"""
from __future__ import annotations

import numpy as np

from imap_robots import collision
from imap_robots import params as P

OPEN_MARGIN = {"gripper3": 0.003, "barrett": np.radians(3)}  # fingers opened for the hand-object check
REACH_ZONE = (0.35, 0.95)    # m, horizontal distance arm base - mass centre (PA10 workspace)


def finger_joints(robot, fingers: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Finger joint values of the configuration from the contact generator's finger values."""
    if robot.end_effector == "gripper3":
        return np.clip(fingers + margin, *P.GRIPPER3_STROKE)
    spread, inner = fingers[0], np.clip(fingers[1:] - margin, *P.BH_INNER_RANGE)
    return robot.barrett_joints(spread, inner)


class HandChecker:
    """The end effector alone placed at grasp frames, checked with coal against meshes."""

    def __init__(self, robot, obstacles):
        """obstacles: list of (coal geometry, coal transform); the object first."""
        self.robot = robot
        self.ids = collision.geometry_ids(robot, list(robot.finger_names) + [P.ARM_JOINTS[-1]])
        self.ids = [i for i in self.ids if not robot.geom.geometryObjects[i].name.startswith("link6")]
        self.obstacles = obstacles
        self.data = robot.data()

    def placements(self, fingers) -> list[np.ndarray]:
        """Hand geometry poses in the tool frame for the given finger joint values."""
        q = self.robot.neutral()
        q[self.robot.finger_idx] = fingers
        collision.place_geometries(self.robot, q, self.data)
        tool = self.robot.frame_pose(q, "tool", self.data)
        inv = np.linalg.inv(tool)
        return [inv @ self.data.geom.oMg[i].homogeneous for i in self.ids]

    def free(self, frame_world: np.ndarray, fingers: np.ndarray) -> bool:
        import coal

        req = coal.CollisionRequest()
        margin_open = OPEN_MARGIN[self.robot.end_effector]
        for margin, obstacles in ((margin_open, self.obstacles[:1]), (0.0, self.obstacles[1:])):
            if not obstacles:
                continue
            rel = self.placements(finger_joints(self.robot, fingers, margin))
            for gid, t in zip(self.ids, rel):
                g = self.robot.geom.geometryObjects[gid].geometry
                tf = collision.transform(frame_world @ t)
                for obj, obj_tf in obstacles:
                    res = coal.CollisionResult()
                    if coal.collide(g, tf, obj, obj_tf, req, res):
                        return False
        return True


def base_placements(center_world: np.ndarray, rng: np.random.Generator, count: int = 32,
                    start=None) -> np.ndarray:
    """(count, 3) base poses (x, y, theta) putting the arm base in the grasp reachable zone.

    Headings: facing the object, side-on (either side) and in between, in that order of
    preference; a start base pose, if given, comes first (no base motion needed)."""
    psi = rng.uniform(-np.pi, np.pi, count)
    dist = rng.uniform(*REACH_ZONE, count)
    arm_xy = center_world[:2] + dist[:, None] * np.stack([np.cos(psi), np.sin(psi)], 1)
    facing = psi + np.pi
    offsets = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi / 4, -np.pi / 4])
    heading = facing + offsets[np.arange(count) % len(offsets)] + rng.normal(0, 0.1, count)
    heading = np.arctan2(np.sin(heading), np.cos(heading))
    mount = np.array(P.ARM_MOUNT)
    c, s = np.cos(heading), np.sin(heading)
    base_xy = arm_xy - np.stack([c * mount[0] - s * mount[1], s * mount[0] + c * mount[1]], 1)
    poses = np.column_stack([base_xy, heading])
    if start is not None:
        poses = np.vstack([np.asarray(start, float)[None], poses])
    return poses


def clear_bases(robot, scene, base_poses: np.ndarray, data=None) -> np.ndarray:
    """The base placements whose platform is free of the obstacles and the object (once per plan:
    no grasp can make a colliding platform free)."""
    data = data or scene.data()
    q = robot.neutral()
    keep = []
    for k, base in enumerate(base_poses):
        q[robot.base_idx] = base
        pairs = scene.collisions(q, data, stop_at_first=False)
        if not any(a.startswith("base_link") or b.startswith("base_link") for a, b in pairs):
            keep.append(k)
    return base_poses[keep]


def arm_frames(robot, base_poses: np.ndarray) -> np.ndarray:
    """(K, 4, 4) world -> arm base transforms of the base placements (computed once per plan)."""
    c, s = np.cos(base_poses[:, 2]), np.sin(base_poses[:, 2])
    world_base = np.repeat(np.eye(4)[None], len(base_poses), 0)
    world_base[:, 0, 0], world_base[:, 0, 1], world_base[:, 1, 0], world_base[:, 1, 1] = c, -s, s, c
    world_base[:, :2, 3] = base_poses[:, :2]
    return np.linalg.inv(world_base @ robot.base_to_arm)


def reach(robot, scene, tool_world: np.ndarray, fingers: np.ndarray, base_poses: np.ndarray,
          seed_arm=None, data=None, to_arm=None):
    """A collision-free whole-robot configuration holding the tool at `tool_world`, or None.

    The PA10's analytic IK is solved for every base placement at once; the solutions are then
    checked for collision in the order of the placements."""
    from imap_robots import pa10_ik

    seed_arm = robot.neutral()[robot.arm_idx] if seed_arm is None else seed_arm
    to_arm = arm_frames(robot, base_poses) if to_arm is None else to_arm
    arms = pa10_ik.solve(to_arm @ (tool_world @ np.linalg.inv(robot.flange_to_tool)), seed_arm)
    data = data or scene.data()
    q = robot.neutral()
    q[robot.finger_idx] = finger_joints(robot, fingers)
    for k in np.flatnonzero(~np.isnan(arms).any(1)):
        q[robot.base_idx], q[robot.arm_idx] = base_poses[k], arms[k]
        if scene.free(q, data):
            return q.copy()
    return None
