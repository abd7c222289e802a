"""Fingertip placement by closing until contact (thesis 3.6).

From the open position, each finger's closing joint is incremented until the finger collides with
the object. Between the last free position theta_O and the first colliding one theta_C, the
displacement function (eq. 3.18)

    theta_G = (1 - mu) theta_C + mu theta_O,   mu in [0, 1]

is searched (bisection on mu, from the collision side) for the collision-free grasp position
touching the object. Each finger stops on its own; the Barrett hand's outer joints follow their
inner joint through the coupling theta_outer = offset + tau theta_inner (eq. 3.9).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import collision
from . import params as P

TOLERANCE = 1e-4  # m (gripper) or rad (Barrett): how close to the surface a finger stops


@dataclass(frozen=True)
class Finger:
    name: str
    joint: int                  # closing joint index in the configuration
    coupled: int | None         # coupled outer joint (Barrett), or None
    open: float
    closed: float
    step: float                 # increment of the closing search
    geom_ids: tuple             # collision geometries that move with this finger


@dataclass
class Contact:
    finger: str
    position: float             # closing joint value at the grasp position
    contact: bool
    point: np.ndarray           # world, on the object
    normal: np.ndarray          # world, the object's outward normal there


def fingers(robot) -> list[Finger]:
    ix = robot.index
    if robot.end_effector == "gripper3":
        lo, hi = P.GRIPPER3_STROKE
        return [Finger(n, ix[n], None, hi, lo, 0.002, tuple(collision.geometry_ids(robot, [n])))
                for n in P.GRIPPER3_JOINTS]
    lo, hi = P.BH_INNER_RANGE
    return [Finger(f"f{i}", ix[f"bh_f{i}_inner"], ix[f"bh_f{i}_outer"], lo, hi, np.radians(1.0),
                   tuple(collision.geometry_ids(robot, [f"bh_f{i}_inner", f"bh_f{i}_outer"])))
            for i in (1, 2, 3)]


def set_finger(q, finger: Finger, theta: float) -> np.ndarray:
    q = q.copy()
    q[finger.joint] = theta
    if finger.coupled is not None:
        q[finger.coupled] = P.BH_OUTER_OFFSET + P.BH_TAU * theta
    return q


def close_finger(robot, data, q, finger: Finger, obj, obj_tf) -> Contact:
    """Close one finger of configuration q from its open position until contact."""
    direction = np.sign(finger.closed - finger.open)

    def hits(theta):
        collision.place_geometries(robot, set_finger(q, finger, theta), data)
        return collision.collides(robot, data, finger.geom_ids, obj, obj_tf)

    theta_o = finger.open
    if hits(theta_o):  # already touching or inside at the open position
        return _contact(robot, data, q, finger, theta_o, obj, obj_tf)
    n = int(np.ceil(abs(finger.closed - finger.open) / finger.step))
    for k in range(1, n + 1):
        theta_c = finger.open + direction * min(k * finger.step, abs(finger.closed - finger.open))
        if hits(theta_c):
            lo, hi = 0.0, 1.0  # mu: 0 = theta_C (colliding), 1 = theta_O (free)
            while (hi - lo) * abs(theta_c - theta_o) > TOLERANCE:
                mu = (lo + hi) / 2
                if hits((1 - mu) * theta_c + mu * theta_o):
                    lo = mu
                else:
                    hi = mu
            theta_g = (1 - hi) * theta_c + hi * theta_o
            return _contact(robot, data, q, finger, theta_g, obj, obj_tf)
        theta_o = theta_c
    return Contact(finger.name, finger.closed, False, np.zeros(3), np.zeros(3))


def _contact(robot, data, q, finger, theta, obj, obj_tf) -> Contact:
    collision.place_geometries(robot, set_finger(q, finger, theta), data)
    _, _, on_object, normal = collision.nearest(robot, data, finger.geom_ids, obj, obj_tf)
    return Contact(finger.name, float(theta), True, on_object, normal)


def close(robot, q, vertices, faces, object_pose) -> tuple[np.ndarray, list[Contact]]:
    """Close every finger of configuration q around the mesh (object frame) at object_pose.

    Returns the configuration with each finger at its grasp position, and the contacts."""
    v, f = np.asarray(vertices, float), np.asarray(faces, np.int64)
    obj = collision.mesh_bvh(v, f)
    obj_tf = collision.transform(object_pose)
    data = robot.data()
    q = np.asarray(q, float).copy()
    contacts = []
    for finger in fingers(robot):
        c = close_finger(robot, data, q, finger, obj, obj_tf)
        contacts.append(c)
        q = set_finger(q, finger, c.position)
    return q, contacts


def squeezed(robot, q, contacts, intensity: float) -> np.ndarray:
    """Commanded finger positions: past each contact by `intensity` x a squeeze depth, in limits."""
    q = q.copy()
    for finger, c in zip(fingers(robot), contacts):
        if not c.contact:
            continue
        depth = 0.005 if finger.coupled is None else np.radians(5.0)
        theta = c.position + np.sign(finger.closed - finger.open) * intensity * depth
        theta = float(np.clip(theta, min(finger.open, finger.closed), max(finger.open, finger.closed)))
        q = set_finger(q, finger, theta)
    return q


def opened(robot, q) -> np.ndarray:
    for finger in fingers(robot):
        q = set_finger(q, finger, finger.open)
    return q
