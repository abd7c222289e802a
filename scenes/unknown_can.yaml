# The kitchen of scenes/kitchen.yaml with the soup can unseen: it stands on the living-room table, the
# camera sees it, but nobody has modelled it (thesis 5.2.3: ObjMod builds its model from views,
# /objmod/model_from_views; `imap demo --unknown-object`). Metres and radians; world z up, the floor at z = 0.
# Jido (a Neobotix-class base 0.65 x 0.53 m carrying the PA10, shoulder at ~0.72 m) starts at the
# origin facing +x. Format: src/objmod_node/objmod_node/scene_file.py.
robot:
  end_effector: gripper3
  base: [0.0, 0.0, 0.0]          # x, y, theta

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

unseen:                          # in the world, not in the world model: only the camera sees it
  - id: soup_can
    source: ycb:005_tomato_soup_can
    on: living_table
    xy: [-0.25, -0.28]           # 28 cm beside the mug
    yaw: 0.0
