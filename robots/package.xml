<?xml version="1.0"?>
<package format="2">
  <name>toolbox_robots</name>
  <version>0.1.0</version>
  <description>
    Robot models of the toolbox, loaded through Drake's PackageMap as
    package://toolbox_robots/... so that nothing is downloaded at run time.
    toolbox_iiwa14: a 7-DOF arm with the public kinematics and joint limits of the KUKA
    LBR iiwa 14 (joint origins and axes as in Drake's iiwa14 URDF), primitive collision
    geometry (capsules and spheres) and a fixed two-finger gripper.
  </description>
  <maintainer email="toolbox@example.com">toolbox</maintainer>
  <license>BSD-3-Clause</license>
</package>
