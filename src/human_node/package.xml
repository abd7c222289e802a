<?xml version="1.0"?>
<package format="3">
  <name>human_node</name>
  <version>0.1.0</version>
  <description>human: the simplified human receiver of the hand-over (thesis 2.4, 3.7.1): its hand poster and the take.</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>genom</exec_depend>
  <exec_depend>imap_interfaces</exec_depend>
  <exec_depend>imap_robots</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
