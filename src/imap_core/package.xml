<?xml version="1.0"?>
<package format="3">
  <name>imap_core</name>
  <version>0.1.0</version>
  <description>The ROS-free core every IMAP node shares: mesh checks, mass properties, pose math, friction cones, named errors.</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <export><build_type>ament_python</build_type></export>
</package>
