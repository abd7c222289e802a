"""The human hand model of thesis 3.7.1 (Fig. 3.15): a palm, and the thumb opposing the index and
middle fingers (the three fingers of a force-closure grasp; the ring and little fingers, which "will
increase the stability", are not contacts), each finger a planar chain of three links.

Each finger has four joints: theta_1 spreads it (set once, as the Barrett hand's spread: here the
fingers' planes are fixed, parallel to the hand's X-Z plane), theta_2 flexes the proximal link, and
the tendon couples the others: theta_3 = tau theta_2 (the thesis' simplification) and
theta_4 = 2/3 theta_3 [Rijpkema 91]. The links' angles from the approach axis are therefore
theta_2, (1 + tau) theta_2 and (1 + 5/3 tau) theta_2 (the angles of eq. 3.19).

The hand frame is a grasp frame as the robots' tool frames: origin at the grasp centre, X the
closing direction (the thumb at -X closes along +X, the index and middle fingers at +X along -X),
Y across the fingers, Z the approach, out of the palm towards the object. The palm's front face is
AHEAD behind the origin; the fingers stand on it, straight along Z when open (the hand opened to
take an offered object), OPENING apart: the widest object the hand takes.
"""
from __future__ import annotations

from functools import lru_cache

import coal
import numpy as np

PALM = (0.10, 0.085, 0.03)      # m: thumb base -> knuckles (x), across the knuckles (y), thickness (z)
AHEAD = 0.04                    # m from the palm's front face to the grasp frame's origin
PALM_OFFSET = AHEAD + PALM[2] / 2   # the palm box centre behind the grasp frame, along -Z
OPENING = PALM[0]               # m between the thumb's base and the fingers' (open, fingers along Z)
FINGER_RADIUS = 0.009           # m: a finger is a chain of capsules of this radius
# (name, base (x, y) on the palm's front face, closing direction along X, link lengths L1 L2 L3 in m):
# an adult's proximal, middle and distal phalanges (the thumb: metacarpal, proximal, distal)
FINGERS = (
    ("thumb", (-OPENING / 2, 0.0), +1.0, (0.046, 0.032, 0.025)),
    ("index", (OPENING / 2, 0.0105), -1.0, (0.039, 0.022, 0.016)),
    ("middle", (OPENING / 2, -0.0105), -1.0, (0.044, 0.026, 0.018)),
)
FLEXION = (0.0, np.radians(90))     # theta_2 range (MCP)
PIP_LIMIT = np.radians(110)         # theta_3 = tau theta_2 at most this
TAUS = (0.6, 1.0, 1.4)              # the tendon ratios tried (each gives its own finger trajectories)
JOINTS = ("hh_tau", "hh_thumb_flexion", "hh_index_flexion", "hh_middle_flexion")   # the hand's values


def link_angles(theta2, tau) -> np.ndarray:
    """(..., 3) angles of the three links from the approach axis (theta_3 = tau theta_2,
    theta_4 = 2/3 theta_3)."""
    theta2 = np.asarray(theta2, float)[..., None]
    return theta2 * np.array([1.0, 1.0 + tau, 1.0 + 5.0 / 3.0 * tau])


def joints(theta2, tau) -> np.ndarray:
    """(..., 4, 3) the joints J1 (on the palm), J2, J3 and the fingertip of each finger in the hand
    frame, for flexions theta2 (..., 3) (thumb, index, middle) and one tendon ratio tau."""
    theta2 = np.asarray(theta2, float)
    out = np.zeros(theta2.shape + (4, 3))
    for f, (_, (x, y), sign, lengths) in enumerate(FINGERS):
        phi = link_angles(theta2[..., f], tau)
        step = np.stack([sign * np.sin(phi), np.zeros_like(phi), np.cos(phi)], -1) * np.asarray(lengths)[:, None]
        out[..., f, 0, :] = (x, y, -AHEAD)
        out[..., f, 1:, :] = out[..., f, :1, :] + np.cumsum(step, -2)
    return out


@lru_cache(maxsize=None)
def flexions(tau: float, samples: int) -> np.ndarray:
    """The theta_2 samples of a finger trajectory: FLEXION, cut where theta_3 reaches PIP_LIMIT."""
    return np.linspace(FLEXION[0], min(FLEXION[1], PIP_LIMIT / tau), samples)


def _segment(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(..., 4, 4) frames at the middles of segments a b (..., 3), their Z along them."""
    z = b - a
    z = z / np.maximum(np.linalg.norm(z, axis=-1, keepdims=True), 1e-12)
    y = np.broadcast_to([0.0, 1.0, 0.0], z.shape)          # the finger's joint axis (its plane is X-Z)
    out = np.zeros(z.shape[:-1] + (4, 4))
    out[..., :3, 0], out[..., :3, 1], out[..., :3, 2] = np.cross(y, z), y, z
    out[..., :3, 3], out[..., 3, 3] = (a + b) / 2, 1.0
    return out


class HumanHand:
    """The hand as an end effector (end_effector `human_hand`): its values are (tau, theta_2 of the
    thumb, index, middle); its collision volume the palm box and the nine link capsules."""

    end_effector = "human_hand"
    finger_names = JOINTS

    def __init__(self):
        lengths = [length for *_, links in FINGERS for length in links]
        self.shapes = [coal.Box(*PALM)] + [coal.Capsule(FINGER_RADIUS, length) for length in lengths]

    @staticmethod
    def open_fingers() -> np.ndarray:
        return np.array([TAUS[1], 0.0, 0.0, 0.0])

    @staticmethod
    def joints(values, margin: float = 0.0) -> np.ndarray:
        """The hand's values opened by `margin` rad of flexion (within FLEXION)."""
        values = np.array(values, float)
        values[..., 1:] = np.clip(values[..., 1:] - margin, *FLEXION)
        return values

    def placements(self, values) -> np.ndarray:
        """(10, 4, 4) palm and link poses in the hand frame for the values (tau, 3 flexions)."""
        tau, theta2 = float(values[0]), np.asarray(values[1:4], float)
        chain = joints(theta2, tau)                                    # (3, 4, 3)
        palm = np.eye(4)
        palm[2, 3] = -PALM_OFFSET
        links = _segment(chain[:, :-1], chain[:, 1:]).reshape(-1, 4, 4)
        return np.concatenate([palm[None], links])

    def placed(self, frame: np.ndarray, values) -> list:
        """[(coal geometry, coal transform)] of the hand at a world grasp frame."""
        poses = np.asarray(frame, float) @ self.placements(values)
        return [(g, coal.Transform3s(p[:3, :3].copy(), p[:3, 3].copy())) for g, p in zip(self.shapes, poses)]
