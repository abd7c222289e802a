# One exchange configuration of a hand-over (thesis 2.4.1, Alg. 6, Fig. 2.8): the object held by
# both, each chain closed on its grasp.
geometry_msgs/Pose object_pose       # the object frame in the world
sensor_msgs/JointState giver         # the giver's whole configuration (base, arm, fingers)
sensor_msgs/JointState receiver      # the receiver robot's (empty for the human)
geometry_msgs/Pose receiver_hand     # the receiver's tool / hand grasp frame in the world
float64[2] travel                    # s of base motion (giver, receiver) from where they stand
float64[2] manipulability            # Yoshikawa's |det J| of each arm (NaN: the human)
float64 cost                         # the ranking: travel less weighted manipulability (lowest first)
