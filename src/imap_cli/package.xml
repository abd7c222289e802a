<?xml version="1.0"?>
<package format="3">
  <name>imap_cli</name>
  <version>0.1.0</version>
  <description>The `imap` command line: call requests, echo posters, list modules, bring a graph up.</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>genom</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>imap_robots</exec_depend>
  <exec_depend>imap_core</exec_depend>
  <exec_depend>camera_node</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
