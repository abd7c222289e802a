# Poster /fingm/state: the finger joints and, per finger, its contact.
std_msgs/Header header
string end_effector
string object_id
sensor_msgs/JointState joints
FingerContact[] fingers
