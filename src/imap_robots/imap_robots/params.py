"""Every number of the robot models, in one place (SI units; thesis 5.1.2-5.1.3, ENVIRONMENT.md).

Jido: a Neobotix MP-L655 differential-drive base carrying a Mitsubishi PA10-6C arm with a gripper
of two fingers and three semi-spherical fingertips. Simulations also use the Barrett BH8 hand.
"""
from math import pi, radians

# Mitsubishi PA10-6C, standard DH rows (d, a, alpha, theta offset): theta_i = q_i + offset_i.
PA10_DH = (
    (0.315, 0.00, pi / 2, 0.0),
    (0.000, 0.45, 0.0, pi / 2),
    (0.000, 0.00, pi / 2, pi / 2),
    (0.500, 0.00, -pi / 2, 0.0),
    (0.000, 0.00, pi / 2, 0.0),
    (0.080, 0.00, 0.0, 0.0),
)
ARM_JOINTS = ("j1", "j2", "j3", "j4", "j5", "j6")
ARM_LIMITS = tuple(radians(d) for d in (177, 91, 137, 255, 165, 360))  # +- rad
ARM_SPEED = tuple(radians(d) for d in (200, 200, 260, 360, 360, 450))  # rad/s
# The PA10 data sheet gives no acceleration limit; this is what xarm plans with (rad/s^2).
ARM_ACCEL = tuple(2.0 * v for v in ARM_SPEED)
# Collision radii of the links (m), close to the real arm's housings.
PA10_RADII = {"column": 0.09, "shoulder": 0.085, "upper_arm": 0.07, "elbow": 0.075,
              "forearm": 0.06, "wrist": 0.065, "flange": 0.045}

# Neobotix-class differential-drive base (MP-L655 has no published model; ENVIRONMENT.md).
BASE_JOINTS = ("base_x", "base_y", "base_theta")
BASE_SIZE = (0.65, 0.53, 0.36)       # length x width x height of the body (m)
BASE_CLEARANCE = 0.04                # ground to the body's underside
BASE_WHEEL_Y = 0.26                  # wheels at y = +-0.26, diameter 0.15
BASE_WHEEL_RADIUS = 0.075
BASE_SPEED = (0.6, 1.0)              # max linear (m/s) and angular (rad/s) speed
BASE_ACCEL = (0.8, 1.5)              # m/s^2, rad/s^2
BASE_XY_LIMIT = 50.0                 # the workspace is a 100 m square around the origin
ARM_MOUNT = (0.15, 0.0)              # arm base on top of the body, ahead of the wheel axis

# Jido gripper: finger A carries two fingertips R apart, finger B one, facing them.
GRIPPER3_JOINTS = ("finger_a", "finger_b")   # each: distance of its fingertip centres from the
GRIPPER3_STROKE = (0.0, 0.05)                # grasp plane's centre line, so opening 0-0.10 m
GRIPPER3_SPEED = 0.05                        # m/s per finger
GRIPPER3_TIP_RADIUS = 0.01                   # semi-spherical fingertips, R_f
GRIPPER3_TIP_SPACING = 0.04                  # R: distance between finger A's two fingertips
GRIPPER3_PALM = (0.16, 0.08, 0.05)           # palm box (x along closing, y, z along approach)
GRIPPER3_FINGER_LENGTH = 0.10                # palm face to fingertip centres
# grasp frame (tool): fingertip centres' plane; X closing (A at +X), Z out of the palm.
GRIPPER3_TOOL_Z = GRIPPER3_PALM[2] + GRIPPER3_FINGER_LENGTH

# Barrett BH8 (ENVIRONMENT.md): F1/F2 spread about palm-normal axes at (+-25, 0) mm, F3 fixed at
# (0, -50) mm; knuckle 50 mm, proximal 70 mm, distal 55 mm; inner joint 0-140 deg; the outer joint
# follows theta_outer = BH_OUTER_OFFSET + BH_TAU * theta_inner (thesis eq. 3.9-3.11). Barrett's
# kinematic tables put ~42 deg in that offset for a distal link whose shape is bent; our distal
# link is a straight box, so a 42 deg offset would leave the "open" hand half closed (fingertips
# 2 cm apart): the offset kept here is the small residual bend of the open finger.
BARRETT_JOINTS = ("bh_spread_1", "bh_spread_2", "bh_f1_inner", "bh_f1_outer", "bh_f2_inner",
                  "bh_f2_outer", "bh_f3_inner", "bh_f3_outer")
BH_SPREAD_BASES = ((0.025, 0.0), (-0.025, 0.0))
BH_F3_BASE = (0.0, -0.05)
BH_KNUCKLE, BH_PROXIMAL, BH_DISTAL = 0.05, 0.07, 0.055
BH_INNER_RANGE = (0.0, radians(140))
BH_SPREAD_RANGE = (0.0, pi)
BH_TAU = 1.0 / 3.0
BH_OUTER_OFFSET = radians(10)
BH_SPEED = 1.0                       # rad/s per finger joint
BH_PALM_RADIUS, BH_PALM_HEIGHT = 0.045, 0.08
BH_LINK_WIDTH = 0.022
# hand frame H_F (thesis 3.3.1): on the palm, half the fingers' height out; Y along the fingers'
# closing direction, Z out of the palm.
BH_TOOL_Z = BH_PALM_HEIGHT + 0.06

END_EFFECTORS = ("gripper3", "barrett")

# The wrist depth camera (camera_node, thesis 5.2.3): its optical frame in the flange frame (xyz, rpy),
# beside the palm (its half-width 40 mm, the Barrett palm's radius 45 mm), looking along the approach.
CAMERA_MOUNT = ((0.0, 0.07, 0.03), (0.0, 0.0, 0.0))
