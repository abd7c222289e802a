# One finger of the end effector after closing (fingm): where it stopped and what it touches.
string finger              # finger_a, finger_b (gripper3); f1, f2, f3 (barrett)
float64 position           # its closing joint (m or rad)
bool contact
geometry_msgs/Point point  # world frame, on the object surface
geometry_msgs/Vector3 normal   # world frame, the object's outward surface normal there
