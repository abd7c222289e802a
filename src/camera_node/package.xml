<?xml version="1.0"?>
<package format="3">
  <name>camera_node</name>
  <version>0.1.0</version>
  <description>camera: the wrist depth camera (thesis 5.2.3), simulated by ray casting the world.</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>genom</exec_depend>
  <exec_depend>imap_interfaces</exec_depend>
  <exec_depend>imap_robots</exec_depend>
  <exec_depend>imap_core</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
