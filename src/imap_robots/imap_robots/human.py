"""A simplified human receiver for the hand-over (thesis 2.4: "if we can plan a second grasp on the
object, a human will find it or even a better grasp"; the hand of 3.7.1, Fig. 3.15, as a volume).

A standing adult (1.75 m) at a given pose (x, y, theta) on the floor, facing its x axis: the legs
and the arms at rest are capsules, the torso a box, the head a sphere (coal). The right arm's
reachable workspace is a sphere shell about the shoulder, between a minimal and a maximal reach,
in front of the chest. The hand is given by its grasp frame (as a robot's tool frame: origin at the
grasp centre, Z out of the palm towards the object); its collision volume is the hand of
human_hand (the palm box behind that frame and, at a grasp, the thumb's, index's and middle
finger's links), and the forearm a capsule from the shoulder to the palm.
"""
from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np

from .bodies import shape_mesh
from .human_hand import PALM, PALM_OFFSET, HumanHand

# body frame: x forward, y to the left, z up, origin on the floor between the feet (m)
SHOULDER = (0.0, -0.19, 1.42)     # the right shoulder joint
REACH = (0.30, 0.62)              # shoulder -> palm centre, arm bent to stretched
FRONT = 0.15                      # the palm at least this far in front of the chest's centre plane
APPROACH_COS = -0.3               # palm normal (tool Z) vs shoulder -> palm: not turned back on the body
# the hand of thesis 3.7.1 (human_hand): its palm box (PALM) centred PALM_OFFSET behind the grasp frame
ARM_RADIUS = 0.045
# (name, shape factory, pose in the body frame as (x, y, z) of the shape's centre; capsules along z)
BODY = (
    ("left_leg", lambda: coal.Capsule(0.075, 0.72), (0.0, 0.10, 0.46)),
    ("right_leg", lambda: coal.Capsule(0.075, 0.72), (0.0, -0.10, 0.46)),
    ("torso", lambda: coal.Box(0.24, 0.38, 0.62), (0.0, 0.0, 1.16)),
    ("head", lambda: coal.Sphere(0.11), (0.0, 0.0, 1.63)),
    ("left_arm", lambda: coal.Capsule(ARM_RADIUS, 0.55), (0.0, 0.24, 1.12)),
)


def planar_pose(x: float, y: float, theta: float, z: float = 0.0) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, z], [0, 0, 0, 1.0]])


def _segment_pose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A frame at the middle of segment ab with its z axis along it (for a capsule)."""
    z = (b - a) / max(np.linalg.norm(b - a), 1e-12)
    x = np.cross(z, [1.0, 0, 0]) if abs(z[0]) < 0.9 else np.cross(z, [0, 1.0, 0])
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    pose[:3, 3] = (a + b) / 2
    return pose


@dataclass(frozen=True)
class Human:
    pose: tuple = (0.0, 0.0, 0.0)      # (x, y, theta) on the floor
    name: str = "human"

    @property
    def world(self) -> np.ndarray:
        """4x4 body frame in the world."""
        return planar_pose(*self.pose)

    @property
    def forward(self) -> np.ndarray:
        return self.world[:3, 0]

    @property
    def shoulder(self) -> np.ndarray:
        return (self.world @ np.append(SHOULDER, 1.0))[:3]

    @staticmethod
    def palm_centres(hand_poses: np.ndarray) -> np.ndarray:
        """(N, 3) palm box centres of hand grasp frames (N, 4, 4)."""
        hand_poses = np.asarray(hand_poses, float).reshape(-1, 4, 4)
        return hand_poses[:, :3, 3] - PALM_OFFSET * hand_poses[:, :3, 2]

    def reachable(self, hand_poses: np.ndarray) -> np.ndarray:
        """(N,) the hand can take these grasp frames: the palm centre in the shoulder's sphere shell
        (REACH), in front of the chest (FRONT), the palm not turned back towards the body."""
        hand_poses = np.asarray(hand_poses, float).reshape(-1, 4, 4)
        arm = self.palm_centres(hand_poses) - self.shoulder
        length = np.linalg.norm(arm, axis=1)
        front = (self.palm_centres(hand_poses) - self.world[:3, 3]) @ self.forward
        facing = np.einsum("ni,ni->n", hand_poses[:, :3, 2], arm) / np.maximum(length, 1e-12)
        return (length >= REACH[0]) & (length <= REACH[1]) & (front >= FRONT) & (facing >= APPROACH_COS)

    def body(self) -> list:
        """The standing body: [(name, coal geometry, 4x4 world pose)], fixed."""
        out = []
        for name, shape, centre in BODY:
            local = np.eye(4)
            local[:3, 3] = centre
            out.append((f"{self.name}:{name}", shape(), self.world @ local))
        return out

    def body_meshes(self) -> list:
        """The standing body as triangle meshes: [(name, vertices, faces, 4x4 world pose)] (the
        obstacle form of imap_robots.scene and gP's world: capsules, box and sphere tessellated)."""
        return [(name, *shape_mesh(shape), pose) for name, shape, pose in self.body()]

    def obstacles(self) -> list:
        """The body in imap_robots.scene.Scene's obstacle form (name, coal geometry, None, pose)."""
        return [(name, shape, None, pose) for name, shape, pose in self.body()]

    def hand(self, hand_pose: np.ndarray, values=None) -> list:
        """The reaching hand and arm at a grasp frame: [(name, coal geometry, 4x4 world pose)]: the
        palm box behind the frame, the fingers' links at the hand's `values` (human_hand: tau and
        three flexions; None: the palm alone) and the forearm capsule from the shoulder to the palm."""
        hand_pose = np.asarray(hand_pose, float)
        hand = HumanHand()
        poses = hand_pose @ hand.placements(hand.open_fingers() if values is None else values)
        parts = list(zip(hand.shapes, poses))[:1 if values is None else None]
        arm_end = poses[0][:3, 3] - (PALM[2] / 2 + ARM_RADIUS) * hand_pose[:3, 2]
        length = max(np.linalg.norm(arm_end - self.shoulder), 1e-3)
        names = ["palm"] + [f"{f}{k}" for f in ("thumb", "index", "middle") for k in (1, 2, 3)]
        return [(f"{self.name}:{n}", g, p) for n, (g, p) in zip(names, parts)] + \
            [(f"{self.name}:arm", coal.Capsule(ARM_RADIUS, length), _segment_pose(self.shoulder, arm_end))]
