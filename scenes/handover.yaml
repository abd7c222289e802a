# The hand-over of thesis 2.4 (Fig. 2.6) in the living-room/kitchen scene of kitchen.yaml: robot 1
# (instances qarm, xarm, fingm) takes the soup can from the living-room table and hands it to
# robot 2 (qarm2, xarm2, fingm2: graphs/handover.yaml), which puts it on the kitchen table; or to
# the human. Format: src/objmod_node/objmod_node/scene_file.py (robots, human: agents.py).
robot:
  end_effector: gripper3
  base: [0.0, 0.0, 0.0]          # x, y, theta: facing the living-room table
robots:
  qarm2:
    end_effector: gripper3
    base: [1.3, 1.5, 3.1416]      # between the two tables, facing -x (the kitchen side)
human:
  pose: [0.7, -1.3, 1.5708]       # standing south of the living-room table's near corner, facing +y
                                  # (the robot); robot 2 and the kitchen side stay clear

fixed:
  - id: living_table             # 1.4 m ahead of the robot
    box: [0.8, 0.8, 0.72]
    xyz: [1.4, 0.0, 0.36]        # the box centre
    support: true
  - id: kitchen_table            # 2 m to the robot's left
    box: [0.8, 0.8, 0.72]
    xyz: [0.0, 2.0, 0.36]
    support: true
  - id: shelf                    # a cabinet open towards +y: floor, one board, top (1.2 m)
    xyz: [1.2, -2.2, 0.0]        # frame: centre of its footprint on the floor
    support: true                # on: shelf, level: 0 floor board, 1 middle board, 2 top
    boxes:
      - {box: [0.02, 0.4, 1.2], xyz: [-0.39, 0.0, 0.6]}   # sides
      - {box: [0.02, 0.4, 1.2], xyz: [0.39, 0.0, 0.6]}
      - {box: [0.8, 0.02, 1.2], xyz: [0.0, -0.19, 0.6]}   # back
      - {box: [0.8, 0.4, 0.02], xyz: [0.0, 0.0, 0.11]}    # floor board (top at 0.12 m)
      - {box: [0.8, 0.4, 0.02], xyz: [0.0, 0.0, 0.6]}     # middle board (top at 0.61 m)
      - {box: [0.8, 0.4, 0.02], xyz: [0.0, 0.0, 1.19]}    # top (1.2 m)
  # The room: 4.6 x 5.6 m, walls 2 m high.
  - {id: wall_east, box: [0.1, 5.8, 2.0], xyz: [3.05, 0.25, 1.0]}
  - {id: wall_west, box: [0.1, 5.8, 2.0], xyz: [-1.65, 0.25, 1.0]}
  - {id: wall_north, box: [4.6, 0.1, 2.0], xyz: [0.7, 3.1, 1.0]}
  - {id: wall_south, box: [4.6, 0.1, 2.0], xyz: [0.7, -2.6, 1.0]}

objects:
  - id: mug
    source: ycb:025_mug
    on: living_table
    xy: [-0.25, 0.0]             # 15 cm from the table's near edge, in front of the robot
    yaw: 0.0
  - id: soup_can
    source: ycb:005_tomato_soup_can
    on: living_table
    xy: [-0.25, -0.2]            # beside the mug
    yaw: 0.0
