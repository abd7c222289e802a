<?xml version="1.0"?>
<package format="3">
  <name>genom</name>
  <version>0.1.0</version>
  <description>A GenoM-like module kit on rclpy: modules, posters, execution tasks, activities with codels.</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>imap_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>imap_core</exec_depend>
  <export><build_type>ament_python</build_type></export>
</package>
