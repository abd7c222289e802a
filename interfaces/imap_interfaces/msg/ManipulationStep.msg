# One step of a manipulation path (RG_op, thesis 2.1.7): pick the object with `grasp` where the
# previous step left it (or where it is), carry it, put it down at `placement` and let go. A
# transit (robot alone) to grasp_configuration comes before, a transfer (robot with the object) to
# release_configuration after; both paths are PP_op's.
imap_interfaces/Grasp grasp            # world frame at the pick; its configuration grasps the object there
geometry_msgs/Pose placement           # object frame in the world where this step puts it
string support_id                      # the support it rests on there
sensor_msgs/JointState grasp_configuration     # base, arm, fingers: the object held at the pick
sensor_msgs/JointState release_configuration   # holding it release_height above the placement
float64 release_height                 # m: the object is let go this far above its rest pose
