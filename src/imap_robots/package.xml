<?xml version="1.0"?>
<package format="3">
  <name>imap_robots</name>
  <version>0.1.0</version>
  <description>Robot descriptions (PA10-6C on a Neobotix-class base, Jido gripper, Barrett BH8), kinematics and collision with pinocchio and coal, the PA10's analytic inverse kinematics.</description>
  <maintainer email="imap@example.org">IMAP developers</maintainer>
  <license>Apache-2.0</license>
  <export><build_type>ament_python</build_type></export>
</package>
