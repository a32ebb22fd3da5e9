<?xml version="1.0"?>
<!-- A 7-DOF arm with the public kinematics and joint limits of the KUKA LBR iiwa 14
     (joint origins, axes and limits as in Drake's iiwa14 URDF), primitive geometry only
     (capsules, cylinders, spheres: the same shapes for visual and collision) and a fixed
     two-finger gripper. Frame gripper_tcp sits between the fingertips, +z is the approach
     axis. Self collisions inside the shoulder (links 0-2) and inside the wrist (links 5-7
     and the gripper) are filtered: the primitive shapes overlap there at ordinary angles. -->
<robot name="toolbox_iiwa14" xmlns:drake="http://drake.mit.edu">
  <material name="orange"><color rgba="1.0 0.42 0.04 1.0"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.6 1.0"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1.0"/></material>
  <link name="iiwa_link_0">
    <inertial><origin xyz="-0.1 0 0.07" rpy="0 0 0"/><mass value="5.0"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="-0.01 0 0.075" rpy="0 0 0"/><geometry><cylinder radius="0.12" length="0.15"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="-0.01 0 0.075" rpy="0 0 0"/><geometry><cylinder radius="0.12" length="0.15"/></geometry></collision>
  </link>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 -0.03 0.12" rpy="0 0 0"/><mass value="5.76"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.11" rpy="0 0 0"/><geometry><capsule radius="0.09" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.11" rpy="0 0 0"/><geometry><capsule radius="0.09" length="0.12"/></geometry></collision>
  </link>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/><mass value="6.35"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0.08 0.025" rpy="1.570796326794897 0 0"/><geometry><capsule radius="0.09" length="0.11"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0.08 0.025" rpy="1.570796326794897 0 0"/><geometry><capsule radius="0.09" length="0.11"/></geometry></collision>
  </link>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0.03 0.13" rpy="0 0 0"/><mass value="3.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0.015 0.12" rpy="0 0 0"/><geometry><capsule radius="0.085" length="0.13"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.015 0.12" rpy="0 0 0"/><geometry><capsule radius="0.085" length="0.13"/></geometry></collision>
  </link>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0.067 0.034" rpy="0 0 0"/><mass value="3.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0.075 0.02" rpy="1.570796326794897 0 0"/><geometry><capsule radius="0.085" length="0.1"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0.075 0.02" rpy="1.570796326794897 0 0"/><geometry><capsule radius="0.085" length="0.1"/></geometry></collision>
  </link>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/><mass value="3.5"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0.015 0.075" rpy="0 0 0"/><geometry><capsule radius="0.075" length="0.12"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0.015 0.075" rpy="0 0 0"/><geometry><capsule radius="0.075" length="0.12"/></geometry></collision>
  </link>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0.0006 0.0004" rpy="0 0 0"/><mass value="1.8"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0.015 0" rpy="0 0 0"/><geometry><sphere radius="0.075"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0.015 0" rpy="0 0 0"/><geometry><sphere radius="0.075"/></geometry></collision>
  </link>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="1.2"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.0225" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.045"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.0225" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.045"/></geometry></collision>
  </link>
  <link name="gripper_base">
    <inertial><origin xyz="0 0 0.04" rpy="0 0 0"/><mass value="0.6"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.025" rpy="1.570796326794897 0 0"/><geometry><capsule radius="0.025" length="0.11"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="0 0.05 0.08" rpy="0 0 0"/><geometry><capsule radius="0.012" length="0.06"/></geometry><material name="dark"/></visual>
    <visual><origin xyz="0 -0.05 0.08" rpy="0 0 0"/><geometry><capsule radius="0.012" length="0.06"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.025" rpy="1.570796326794897 0 0"/><geometry><capsule radius="0.025" length="0.11"/></geometry></collision>
    <collision><origin xyz="0 0.05 0.08" rpy="0 0 0"/><geometry><capsule radius="0.012" length="0.06"/></geometry></collision>
    <collision><origin xyz="0 -0.05 0.08" rpy="0 0 0"/><geometry><capsule radius="0.012" length="0.06"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/><child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/><child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.570796326794897 0 3.141592653589793"/><axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="300" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/><child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.570796326794897 0 3.141592653589793"/><axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="1.7453292519943295"/>
  </joint>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/><child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.570796326794897 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="300" velocity="1.3089969389957472"/>
  </joint>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/><child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.570796326794897 3.141592653589793 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.96705972839" upper="2.96705972839" effort="300" velocity="2.2689280275926285"/>
  </joint>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/><child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.570796326794897 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.09439510239" upper="2.09439510239" effort="300" velocity="2.356194490192345"/>
  </joint>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/><child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.570796326794897 3.141592653589793 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.05432619099" upper="3.05432619099" effort="300" velocity="2.356194490192345"/>
  </joint>
  <joint name="gripper_mount" type="fixed">
    <parent link="iiwa_link_7"/><child link="gripper_base"/><origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
  <link name="gripper_tcp"/>
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="gripper_base"/><child link="gripper_tcp"/><origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
  <drake:collision_filter_group name="shoulder">
    <drake:member link="iiwa_link_0"/>
    <drake:member link="iiwa_link_1"/>
    <drake:member link="iiwa_link_2"/>
    <drake:ignored_collision_filter_group name="shoulder"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="wrist">
    <drake:member link="iiwa_link_5"/>
    <drake:member link="iiwa_link_6"/>
    <drake:member link="iiwa_link_7"/>
    <drake:member link="gripper_base"/>
    <drake:ignored_collision_filter_group name="wrist"/>
  </drake:collision_filter_group>
</robot>
