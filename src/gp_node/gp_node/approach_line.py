"""The pre-shaped hand along the approach line: SG_op's and RG_op's collision filter (thesis 3.4.2,
2.1.6) checks the hand where the approach will bring it, not only at the grasp.

PP_op's approach (motions.approach_ends) pre-shapes the fingers (motions.preshape) APPROACH back
along the tool's Z and moves the tool in a straight line to the grasp. A grasp whose hand is free at
the grasp may still sweep through the object on the way in (a finger through a mug's handle or
wall): the filter places the pre-shaped hand at SAMPLES points of that line, from the grasp to the
pre-grasp, against the obstacles first for every candidate at once (hand_obstacles' planes), then
in coal against the object and the obstacles left undecided. The hand must also let the object go
where it took it: opened fully at the grasp and back along the line (the retreat), it is free of the
object (release_free).
"""
from __future__ import annotations

import numpy as np

from imap_robots.fingertip_placement import opened

from .hand_obstacles import COLLIDES, FREE, UNKNOWN
from .motions import APPROACH, preshape
from .reach import finger_joints

FINE = 9       # 1 cm apart (the fingertips' radius): IGP_op's hands (way_in, Hands.apart)
SAMPLES = 5    # 2 cm apart: the whole robot's SG_op (a fingertip sphere may pass between two: FINE is exact)


def line_frames(frames: np.ndarray, distance: float = APPROACH, samples: int = SAMPLES) -> np.ndarray:
    """(N, S, 4, 4): the tool frames (N, 4, 4) moved back along their own Z from 0 to `distance`."""
    back = np.linspace(0.0, distance, samples)
    out = np.repeat(np.asarray(frames, float)[:, None], samples, 1)
    out[..., :3, 3] -= back[None, :, None] * out[..., :3, 2]
    return out


def preshaped(robot, fingers: np.ndarray) -> np.ndarray:
    """(N, k) finger joints of the approach for the contact generator's values (N, ...)."""
    return np.array([preshape(robot, finger_joints(robot, f)) for f in np.asarray(fingers, float)])


def line_states(hand, frames_world: np.ndarray, fingers: np.ndarray, samples: int = SAMPLES) -> np.ndarray:
    """(N,) COLLIDES / UNKNOWN / FREE: the pre-shaped hand (reach.HandChecker `hand`) at every sample
    of the lines against the obstacles' planes (not the object), all candidates and samples at once."""
    n = len(frames_world)
    if hand.linear is None or not n:
        return np.full(n, UNKNOWN)
    rel = hand.placements(preshaped(hand.robot, fingers))                       # (N, G, 4, 4)
    poses = np.einsum("nsij,ngjk->nsgik", line_frames(frames_world, samples=samples), rel)
    states = hand.convex.states(hand.shapes, poses.reshape(-1, *poses.shape[2:])).reshape(n, -1)
    return np.where((states == COLLIDES).any(1), COLLIDES, np.where((states == FREE).all(1), FREE, UNKNOWN))


def line_free(hand, frame_world: np.ndarray, fingers: np.ndarray, others, samples: int = SAMPLES) -> bool:
    """coal: the pre-shaped hand at no sample of the line touches one of `others` [(coal geometry,
    coal transform)] (the object, the obstacles the planes left undecided)."""
    return _line_clear(hand, frame_world, preshaped(hand.robot, np.asarray(fingers, float)[None])[0], others, samples)


def release_free(hand, frame_world: np.ndarray, fingers: np.ndarray, obj, samples: int = SAMPLES) -> bool:
    """coal: the hand opened at the grasp (fingm's open, to let go) and along the line (PP_op's retreat
    departs back along the tool's Z) does not touch the object `obj` [(coal geometry, coal transform)]:
    a Barrett hand whose wide-open fingers would stand in a mug's wall could take it, not let it go."""
    robot = hand.robot
    q = robot.neutral()
    q[robot.finger_idx] = finger_joints(robot, np.asarray(fingers, float))
    return _line_clear(hand, frame_world, opened(robot, q)[robot.finger_idx], obj, samples)


def _line_clear(hand, frame_world, joints, others, samples: int = SAMPLES) -> bool:
    return not any(hand.hits(f, joints, others) for f in line_frames(np.asarray(frame_world)[None], samples=samples)[0])
