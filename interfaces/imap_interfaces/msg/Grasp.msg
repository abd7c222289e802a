# A grasp (thesis 3.2.1): the grasp frame, the contact points on the object surface and their
# inward normals, its quality (Ferrari-Canny L1 times the facet-border penalty, 3.5), and the
# whole-robot configuration that realises it.
string object_id
string end_effector                # gripper3 | barrett
geometry_msgs/Pose grasp_frame     # world frame: the end effector's tool frame at the grasp
geometry_msgs/Point[] contacts     # world
geometry_msgs/Vector3[] normals    # world, pointing into the object
uint32[] facets                    # the mesh triangle of each contact
float64 quality                    # L1 quality x penalty
float64 quality_l1                 # Ferrari-Canny L1 (torques scaled by 1/r)
float64 quality_linf               # L-infinity measure
float64 penalty                    # facet-region penalty factor in (0, 1]
float64 quality_hold               # the largest force at the mass centre resisted in every direction (per unit
                                   # contact force: the wrench hull cut by the pure forces; gravity, a carry)
float64 quality_robust             # expected hold quality under contact, normal and friction perturbations
                                   # (the ranking value)
bool force_closure
sensor_msgs/JointState configuration   # base, arm and fingers (empty in free-hand mode)
