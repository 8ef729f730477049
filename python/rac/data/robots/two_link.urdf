<?xml version="1.0" encoding="utf-8"?>
<!--
The two-link elbow arm of Soltanpour & Shafiei (2010), Table 1, written by rac's
scripts/make_robot_models.py (part of rac, BSD-3-Clause).
l1 = l2 = 1 m; point masses m1 = m2 = 1 kg at the distal ends of the links (zero
rotational inertia); both joints turn about z, so the arm moves in the x-y plane of
`base`, q1 from the x axis, q2 relative to link 1. The paper's gravity, 9.8 m/s^2 along
-y, is not part of a URDF: rac.Arm.two_link() sets it. Tip frame `tip` = the second
point mass (the end effector of eq. 47).
-->
<robot name="two_link">
  <link name="base"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="1 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
