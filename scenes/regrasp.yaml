# A box that must be regrasped (issue 12, thesis 2.1.7): a 5 x 8 x 20 cm box lies on one of its
# narrow long sides on the table; it is to stand in a cubby on the same table, a narrow shelf
# (16 cm wide, 26 cm high, open towards the robot). In the cubby only a grasp from the front can
# hold it (its top board, walls and back stop every other approach), and with the box lying as it
# is that grasp comes from below, through the table: the box must be put down once in between
# (RG_op), turned so that the front grasp is free, and grasped again. Format:
# src/objmod_node/objmod_node/scene_file.py. Metres and radians; world z up.
robot:
  end_effector: gripper3
  base: [0.0, 0.0, 0.0]          # x, y, theta

fixed:
  - id: table
    box: [0.8, 1.2, 0.72]
    xyz: [1.2, 0.0, 0.36]        # top at 0.72 m, near edge 0.8 m ahead of the robot
    support: true
  - id: cubby                    # frame: centre of its footprint on the table top
    xyz: [0.96, -0.35, 0.72]
    boxes:
      - {box: [0.16, 0.02, 0.28], xyz: [0.0, 0.09, 0.14]}    # sides: 16 cm apart inside
      - {box: [0.16, 0.02, 0.28], xyz: [0.0, -0.09, 0.14]}
      - {box: [0.02, 0.20, 0.28], xyz: [0.07, 0.0, 0.14]}    # back
      - {box: [0.16, 0.20, 0.02], xyz: [0.0, 0.0, 0.27]}     # top board: 26 cm above the table
  - {id: wall_east, box: [0.1, 4.0, 2.0], xyz: [2.4, 0.0, 1.0]}

objects:
  - id: box                      # x 5 cm (the grasped width), y 8 cm, z 20 cm (long)
    box: [0.05, 0.08, 0.20]
    xyz: [1.0, 0.25, 0.7605]     # lying on its +y face (y down), long axis along the world y
    rpy: [-1.5707963267948966, 0.0, 0.0]

# The goal of the tests: standing in the cubby, its +y face (the 5 x 20 cm one) towards the robot
#   target: xyz [0.92, -0.35, 0.82], rpy [0, 0, 1.5707963267948966]
