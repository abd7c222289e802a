"""URDF of the whole robot, generated from `params`: base (x, y, theta) + PA10-6C + end effector.

The PA10 is built from its standard DH table: URDF link i is DH frame i-1 turned by the joint, so
`flange` is exactly DH frame 6 (checked against an independent DH product in the tests).
Collision shapes are primitives (cylinders, boxes, spheres) of the links' real sizes; `tool` is
the end effector's grasp frame (gripper: fingertip plane; Barrett: hand frame H_F).
"""
from __future__ import annotations

import sys
from math import pi

from . import params as P


def _origin(xyz=(0, 0, 0), rpy=(0, 0, 0)) -> str:
    f = lambda v: " ".join(f"{x:.9g}" for x in v)  # noqa: E731
    return f'<origin xyz="{f(xyz)}" rpy="{f(rpy)}"/>'


def _link(name: str, shapes=(), mass: float = 0.5) -> str:
    geo = "".join(f"<collision>{_origin(*pose)}<geometry>{shape}</geometry></collision>"
                  for shape, pose in shapes)
    vis = "".join(f"<visual>{_origin(*pose)}<geometry>{shape}</geometry></visual>"
                  for shape, pose in shapes)
    inertia = '<inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>'
    return (f'<link name="{name}"><inertial><mass value="{mass}"/>{inertia}</inertial>'
            f"{vis}{geo}</link>")


def _joint(name, kind, parent, child, origin, axis=(0, 0, 1), limits=None, speed=1.0) -> str:
    lim = ""
    if limits is not None:
        lim = f'<limit lower="{limits[0]:.9g}" upper="{limits[1]:.9g}" effort="100" velocity="{speed:.9g}"/>'
    ax = "" if kind == "fixed" else f'<axis xyz="{" ".join(map(str, axis))}"/>'
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f"{origin}{ax}{lim}</joint>")


def cyl(r, length):
    return f'<cylinder radius="{r}" length="{length}"/>'


def box(x, y, z):
    return f'<box size="{x} {y} {z}"/>'


def sphere(r):
    return f'<sphere radius="{r}"/>'


def base() -> list[str]:
    lx, ly, lz = P.BASE_SIZE
    lim = P.BASE_XY_LIMIT
    wheel = (cyl(P.BASE_WHEEL_RADIUS, 0.05), None)
    body = [(box(lx, ly, lz), ((0, 0, P.BASE_CLEARANCE + lz / 2), (0, 0, 0)))]
    body += [(wheel[0], ((0, s * P.BASE_WHEEL_Y, P.BASE_WHEEL_RADIUS), (pi / 2, 0, 0)))
             for s in (1, -1)]
    return [
        "<link name='world'/>", _link("base_x_link"), _link("base_y_link"),
        _link("base_link", body, mass=100.0),
        _joint("base_x", "prismatic", "world", "base_x_link", _origin(), (1, 0, 0), (-lim, lim),
               P.BASE_SPEED[0]),
        _joint("base_y", "prismatic", "base_x_link", "base_y_link", _origin(), (0, 1, 0),
               (-lim, lim), P.BASE_SPEED[0]),
        _joint("base_theta", "revolute", "base_y_link", "base_link", _origin(), (0, 0, 1),
               (-2 * pi, 2 * pi), P.BASE_SPEED[1]),
    ]


def arm(parent="base_link") -> list[str]:
    r = P.PA10_RADII
    top = P.BASE_CLEARANCE + P.BASE_SIZE[2]
    d1, a2, d4, d6 = P.PA10_DH[0][0], P.PA10_DH[1][1], P.PA10_DH[3][0], P.PA10_DH[5][0]
    shapes = {
        "link1": [(cyl(r["column"], d1 - 0.05), ((0, 0, (d1 - 0.05) / 2), (0, 0, 0)))],
        "link2": [(cyl(r["shoulder"], 0.19), ((0, 0, 0), (0, 0, 0))),
                  (cyl(r["upper_arm"], a2 - 0.21), ((0.09 + (a2 - 0.21) / 2, 0, 0), (0, pi / 2, 0)))],
        "link3": [(cyl(r["elbow"], 0.16), ((0, 0, 0), (0, 0, 0)))],
        "link4": [(cyl(r["forearm"], d4 - 0.235), ((0, 0, 0.16 + (d4 - 0.235) / 2), (0, 0, 0)))],
        "link5": [(sphere(r["wrist"]), ((0, 0, 0), (0, 0, 0)))],
        "link6": [(cyl(r["flange"], d6), ((0, 0, d6 / 2), (0, 0, 0)))],
    }
    out = [_link("arm_base", [(cyl(0.1, 0.04), ((0, 0, 0.02), (0, 0, 0)))], mass=5.0),
           _joint("arm_mount", "fixed", parent, "arm_base", _origin((*P.ARM_MOUNT, top)))]
    prev_d = prev_a = prev_alpha = 0.0
    prev = "arm_base"
    for i, (d, a, alpha, offset) in enumerate(P.PA10_DH):
        name = f"link{i + 1}"
        # origin of joint i = previous DH row's Tz(d) Tx(a) Rx(alpha), then Rz(theta offset)
        origin = _origin((prev_a, 0, prev_d), (prev_alpha, 0, 0)) if offset == 0 else \
            _nested_origin(prev_d, prev_a, prev_alpha, offset)
        out += [_link(name, shapes[name], mass=3.0),
                _joint(P.ARM_JOINTS[i], "revolute", prev, name, origin, (0, 0, 1),
                       (-P.ARM_LIMITS[i], P.ARM_LIMITS[i]), P.ARM_SPEED[i])]
        prev, prev_d, prev_a, prev_alpha = name, d, a, alpha
    out += [_link("flange"), _joint("flange_joint", "fixed", prev, "flange", _origin((0, 0, prev_d)))]
    return out


def _nested_origin(d, a, alpha, offset) -> str:
    """Tz(d) Tx(a) Rx(alpha) Rz(offset) as one URDF origin (fixed-axis rpy = R = Rz Ry Rx)."""
    import numpy as np

    ca, sa, co, so = np.cos(alpha), np.sin(alpha), np.cos(offset), np.sin(offset)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    rz = np.array([[co, -so, 0], [so, co, 0], [0, 0, 1]])
    rot = rx @ rz
    roll = np.arctan2(rot[2, 1], rot[2, 2])
    pitch = np.arcsin(-np.clip(rot[2, 0], -1, 1))
    yaw = np.arctan2(rot[1, 0], rot[0, 0])
    return _origin((a, 0, d), (roll, pitch, yaw))


def gripper3(parent="flange") -> list[str]:
    px, py, pz = P.GRIPPER3_PALM
    r, tip_z, spacing = P.GRIPPER3_TIP_RADIUS, P.GRIPPER3_TOOL_Z, P.GRIPPER3_TIP_SPACING
    length = P.GRIPPER3_FINGER_LENGTH
    plate_z = (pz + tip_z - r) / 2

    def finger(tips_y, sign):
        """Finger link shapes in its frame (x = 0 at its fingertip centres), plate outside."""
        plate = (box(0.008, max(tips_y) - min(tips_y) + 2 * r, length - r),
                 ((sign * (r - 0.002), (max(tips_y) + min(tips_y)) / 2, plate_z), (0, 0, 0)))
        return [plate] + [(sphere(r), ((0, y, tip_z), (0, 0, 0))) for y in tips_y]

    return [
        _link("gripper_palm", [(box(px, py, pz), ((0, 0, pz / 2), (0, 0, 0)))], mass=1.0),
        _joint("gripper_mount", "fixed", parent, "gripper_palm", _origin()),
        _link("finger_a_link", finger((spacing / 2, -spacing / 2), +1), mass=0.2),
        _link("finger_b_link", finger((0.0,), -1), mass=0.2),
        _joint("finger_a", "prismatic", "gripper_palm", "finger_a_link", _origin(), (1, 0, 0),
               P.GRIPPER3_STROKE, P.GRIPPER3_SPEED),
        _joint("finger_b", "prismatic", "gripper_palm", "finger_b_link", _origin(), (-1, 0, 0),
               P.GRIPPER3_STROKE, P.GRIPPER3_SPEED),
        _link("tool"), _joint("tool_joint", "fixed", "gripper_palm", "tool", _origin((0, 0, tip_z))),
    ]


def barrett(parent="flange") -> list[str]:
    w = P.BH_LINK_WIDTH
    h = P.BH_PALM_HEIGHT
    knuckle = [(box(w, P.BH_KNUCKLE, w), ((0, P.BH_KNUCKLE / 2, w / 2), (0, 0, 0)))]
    prox = [(box(w, w, P.BH_PROXIMAL), ((0, 0, P.BH_PROXIMAL / 2), (0, 0, 0)))]
    dist = [(box(w, w, P.BH_DISTAL - w / 2), ((0, 0, (P.BH_DISTAL - w / 2) / 2), (0, 0, 0))),
            (sphere(w / 2), ((0, 0, P.BH_DISTAL - w / 2), (0, 0, 0)))]
    inner_lim, outer = P.BH_INNER_RANGE, P.BH_OUTER_OFFSET
    outer_lim = (outer, outer + P.BH_TAU * inner_lim[1])
    out = [_link("bh_palm", [(cyl(P.BH_PALM_RADIUS, h), ((0, 0, h / 2), (0, 0, 0)))], mass=1.2),
           _joint("bh_mount", "fixed", parent, "bh_palm", _origin())]
    fingers = []
    for i, ((x, y), axis_z) in enumerate(zip(P.BH_SPREAD_BASES, (-1, 1)), start=1):   # apart (BH8)
        out += [_link(f"bh_f{i}_knuckle", knuckle, mass=0.1),
                _joint(f"bh_spread_{i}", "revolute", "bh_palm", f"bh_f{i}_knuckle",
                       _origin((x, y, h)), (0, 0, axis_z), P.BH_SPREAD_RANGE, P.BH_SPEED)]
        fingers.append((i, f"bh_f{i}_knuckle", (0, P.BH_KNUCKLE, w / 2), (1, 0, 0)))
    out += [_link("bh_f3_knuckle"), _joint("bh_f3_mount", "fixed", "bh_palm", "bh_f3_knuckle",
                                           _origin((*P.BH_F3_BASE, h)))]
    fingers.append((3, "bh_f3_knuckle", (0, 0, w / 2), (-1, 0, 0)))
    for i, parent_link, pos, axis in fingers:
        out += [_link(f"bh_f{i}_proximal", prox, mass=0.1), _link(f"bh_f{i}_distal", dist, mass=0.1),
                _joint(f"bh_f{i}_inner", "revolute", parent_link, f"bh_f{i}_proximal",
                       _origin(pos), axis, inner_lim, P.BH_SPEED),
                _joint(f"bh_f{i}_outer", "revolute", f"bh_f{i}_proximal", f"bh_f{i}_distal",
                       _origin((0, 0, P.BH_PROXIMAL)), axis, outer_lim, P.BH_SPEED),
                _link(f"bh_f{i}_tip"),
                _joint(f"bh_f{i}_tip_joint", "fixed", f"bh_f{i}_distal", f"bh_f{i}_tip",
                       _origin((0, 0, P.BH_DISTAL)))]
    out += [_link("tool"), _joint("tool_joint", "fixed", "bh_palm", "tool", _origin((0, 0, P.BH_TOOL_Z)))]
    return out


def camera(parent="flange") -> list[str]:
    """The wrist depth camera's optical frame (z along the tool's approach, x right, y down), beside
    the palm on the flange (a frame only: its small body is not a collision geometry)."""
    return [_link("camera"), _joint("camera_joint", "fixed", parent, "camera", _origin(*P.CAMERA_MOUNT))]


def robot_urdf(end_effector: str = "gripper3") -> str:
    """The whole robot: Neobotix-class base + PA10-6C + `gripper3` or `barrett`."""
    hands = {"gripper3": gripper3, "barrett": barrett}
    if end_effector not in hands:
        raise ValueError(f"unknown end effector {end_effector!r} (one of {sorted(hands)})")
    parts = base() + arm() + hands[end_effector]() + camera()
    return f'<?xml version="1.0"?><robot name="jido_{end_effector}">{"".join(parts)}</robot>'


def main(argv=None) -> None:
    """`imap_urdf [gripper3|barrett]`: print the URDF (for viewers and a full ROS install)."""
    argv = sys.argv[1:] if argv is None else argv
    print(robot_urdf(argv[0] if argv else "gripper3"))
