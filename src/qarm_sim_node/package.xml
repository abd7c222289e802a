<?xml version="1.0"?>
<package format="3">
  <name>qarm_sim_node</name>
  <version>0.1.0</version>
  <description>qarm: the simulated PA10-6C arm on a Neobotix-class base (the robot's joints, servoed at a fixed period).</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>genom</exec_depend>
  <exec_depend>imap_interfaces</exec_depend>
  <exec_depend>imap_robots</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
