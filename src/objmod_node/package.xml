<?xml version="1.0"?>
<package format="3">
  <name>objmod_node</name>
  <version>0.1.0</version>
  <description>ObjMod: the world model (object models, poses, mass properties; scene files).</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>genom</exec_depend>
  <exec_depend>imap_interfaces</exec_depend>
  <exec_depend>imap_robots</exec_depend>
  <exec_depend>imap_core</exec_depend>
  <exec_depend>camera_node</exec_depend>
  <exec_depend>gp_node</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
