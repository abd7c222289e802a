"""Collision filter and whole-robot reachability of a grasp (thesis 3.4.2, Alg. 7).

- hand: the end effector alone, fingers at the grasp, against the object (fingers opened by a
  small margin: they touch it by construction) and the obstacles;
- whole robot: base placements sampled in the grasp reachable zone around the mass centre (the
  arm base between the zone's minimal and maximal distance, the platform facing the object, side-on,
  or in between), the PA10's analytic IK to the grasp frame (batched over placements), and the
  collision check of the whole robot with the environment and the object.
"""
from __future__ import annotations

import coal
import numpy as np

from imap_robots import collision
from imap_robots import params as P
from imap_robots.tool_line import translation_lines

OPEN_MARGIN = {"gripper3": 0.003, "barrett": np.radians(3)}  # fingers opened for the hand-object check
DIAGONALS = np.array([[[sx, sy, 1.0], [-sx, -sy, -1.0]] for sx in (-1, 1) for sy in (-1, 1)])  # of a unit cube
REACH_ZONE = (0.35, 0.95)    # m, horizontal distance arm base - mass centre (PA10 workspace)


def finger_joints(robot, fingers: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Finger joint values of the configuration from the contact generator's finger values."""
    if robot.end_effector == "gripper3":
        return np.clip(fingers + margin, *P.GRIPPER3_STROKE)
    if robot.end_effector == "human_hand":     # imap_robots.human_hand: (tau, three flexions)
        return robot.joints(fingers, margin)
    spread, inner = fingers[0], np.clip(fingers[1:] - margin, *P.BH_INNER_RANGE)
    return robot.barrett_joints(spread, inner)


class HandChecker:
    """The end effector alone placed at grasp frames, checked against meshes: the obstacles first
    for all candidates at once (hand_obstacles), then coal."""

    def __init__(self, robot, obstacles, meshes=()):
        """obstacles: list of (coal geometry, coal transform), the object first; meshes: the
        obstacles (after the object) as (name, vertices, faces, pose), for the vectorised test."""
        from .hand_obstacles import ConvexObstacles

        self.robot = robot
        self.ids = collision.geometry_ids(robot, list(robot.finger_names) + [P.ARM_JOINTS[-1]])
        self.ids = [i for i in self.ids if not robot.geom.geometryObjects[i].name.startswith("link6")]
        self.shapes = [robot.geom.geometryObjects[i].geometry for i in self.ids]
        self.obstacles = obstacles
        self.convex = ConvexObstacles(meshes)
        self.data = robot.data()
        self.linear = self._linear_model()

    def _kinematic(self, fingers) -> np.ndarray:
        q = self.robot.neutral()
        q[self.robot.finger_idx] = fingers
        collision.place_geometries(self.robot, q, self.data)
        inv = np.linalg.inv(self.robot.frame_pose(q, "tool", self.data))
        return np.array([inv @ self.data.geom.oMg[i].homogeneous for i in self.ids])

    def _linear_model(self):
        """(poses at zero, d translation / d finger joint) if the geometries' tool-frame poses are
        affine in the finger joints (prismatic fingers, as the gripper's), else None."""
        k = len(self.robot.finger_idx)
        zero = self._kinematic(np.zeros(k))
        slope = np.stack([self._kinematic(np.eye(k)[j])[:, :3, 3] - zero[:, :3, 3] for j in range(k)], -1)
        for q in np.random.default_rng(0).uniform(0, 0.05, (3, k)):
            got = self._kinematic(q)
            if not (np.allclose(got[:, :3, :3], zero[:, :3, :3], atol=1e-12)
                    and np.allclose(got[:, :3, 3], zero[:, :3, 3] + slope @ q, atol=1e-12)):
                return None
        return zero, slope

    def placements(self, fingers) -> np.ndarray:
        """(G, 4, 4) hand geometry poses in the tool frame for the finger joint values; (N, G, 4, 4)
        for (N, k) values when the model is affine."""
        fingers = np.asarray(fingers, float)
        if self.linear is None:
            return self._kinematic(fingers)
        zero, slope = self.linear
        out = np.broadcast_to(zero, fingers.shape[:-1] + zero.shape).copy()
        out[..., :3, 3] += np.einsum("gij,...j->...gi", slope, fingers)
        return out

    def box_diagonals(self, frames: np.ndarray, fingers: np.ndarray) -> np.ndarray | None:
        """(N, 4 B, 2, 3) the ends of the space diagonals of the hand's B boxes (palm, finger
        plates) at `frames` (N, 4, 4), the fingers opened as `free` opens them for the object; None
        if the hand's geometry is not affine in its finger joints."""
        boxes = [g for g, shape in enumerate(self.shapes) if isinstance(shape, coal.Box)]
        if self.linear is None or not boxes or not len(frames):
            return None
        joints = finger_joints(self.robot, np.asarray(fingers, float), OPEN_MARGIN[self.robot.end_effector])
        poses = np.einsum("nij,ngjk->ngik", frames, self.placements(joints)[:, boxes])
        half = np.array([self.shapes[g].halfSide for g in boxes])                 # (B, 3)
        ends = DIAGONALS[None] * half[:, None, None]                               # (B, 4, 2, 3)
        pts = np.einsum("nbij,bkej->nbkei", poses[..., :3, :3], ends) + poses[:, :, None, None, :3, 3]
        return pts.reshape(len(frames), -1, 2, 3)

    def obstacle_states(self, frames_world: np.ndarray, fingers: np.ndarray) -> np.ndarray:
        """(N,) hand_obstacles.COLLIDES / UNKNOWN / FREE against the obstacles (not the object)."""
        from .hand_obstacles import UNKNOWN

        if self.linear is None or not len(frames_world):
            return np.full(len(frames_world), UNKNOWN)
        rel = self.placements(finger_joints(self.robot, np.asarray(fingers, float)))
        return self.convex.states(self.shapes, np.einsum("nij,ngjk->ngik", frames_world, rel))

    def free(self, frame_world: np.ndarray, fingers: np.ndarray, obstacles: bool = True) -> bool:
        """coal: the hand against the object (fingers opened a little) and, if asked, the obstacles."""
        margin_open = OPEN_MARGIN[self.robot.end_effector]
        return not any(self.hits(frame_world, finger_joints(self.robot, fingers, margin), others)
                       for margin, others in ((margin_open, self.obstacles[:1]),
                                              (0.0, self.obstacles[1:] if obstacles else [])))

    def hits(self, frame_world: np.ndarray, joints: np.ndarray, others) -> bool:
        """coal: the hand at `frame_world`, its finger joints at `joints`, touches one of `others`
        [(coal geometry, coal transform)]."""
        if not others:
            return False
        rel = self.placements(joints)
        return any(collision.collides_any(g, collision.transform(frame_world @ t), others)
                   for g, t in zip(self.shapes, rel))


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
          seed_arm=None, data=None, to_arm=None, lines=()):
    """A collision-free whole-robot configuration holding the tool at `tool_world`, or None;
    `fingers` are the contact generator's finger values."""
    return reach_with_fingers(robot, scene, tool_world, finger_joints(robot, fingers), base_poses,
                              seed_arm, data, to_arm, lines)


def reach_with_fingers(robot, scene, tool_world: np.ndarray, finger_q: np.ndarray, base_poses: np.ndarray,
                       seed_arm=None, data=None, to_arm=None, lines=(), accept=None):
    """As `reach`, the fingers given as joint values. The PA10's analytic IK is solved for every
    base placement at once; the solutions are then checked (joint limits, collision) in the order
    of the placements. `lines`: tool offsets (world, (3,)) the arm must also move the tool by in a
    straight line from there, the base still (tool_line.translation_lines: the approach, the lift):
    a long hand reaching down to a table leaves the arm little room; `accept`(q, data): any further
    test (CT_op: the lowering onto the target clear)."""
    from imap_robots import pa10_ik

    seed_arm = robot.neutral()[robot.arm_idx] if seed_arm is None else seed_arm
    to_arm = arm_frames(robot, base_poses) if to_arm is None else to_arm
    arms = pa10_ik.solve(to_arm @ (tool_world @ np.linalg.inv(robot.flange_to_tool)), seed_arm)
    data = data or scene.data()
    q = robot.neutral()
    q[robot.finger_idx] = finger_q
    for k in np.flatnonzero(~np.isnan(arms).any(1)):
        q[robot.base_idx], q[robot.arm_idx] = base_poses[k], arms[k]
        if robot.within_limits(q)[0] and scene.free(q, data) \
                and all(line is not None for line in translation_lines(robot, q, lines)) \
                and (accept is None or accept(q.copy(), data)):
            return q.copy()
    return None
