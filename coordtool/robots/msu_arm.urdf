<?xml version="1.0"?>
<!-- Kinematic model of a Schunk LWA3-like 7-DOF arm on a Segway RMP 440-like skid-steer base.
     Only the arm chain is used for kinematics (base_link is the arm's mounting flange);
     the visual boxes and cylinders are for viewers such as Foxglove and RViz. -->
<robot name="msu_lwa3">
  <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="blue"><color rgba="0.15 0.35 0.8 1"/></material>
  <link name="arm_base_link">
    <visual><origin xyz="0 0 0.06"/><geometry><cylinder radius="0.07" length="0.12"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="arm_joint_1" type="revolute">
    <parent link="arm_base_link"/><child link="arm_link_1"/>
    <origin xyz="0 0 0.250" rpy="0 0 3.141592653589793"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" velocity="2.0" effort="100"/>
  </joint>
  <link name="arm_link_1">
    <visual><origin xyz="0 0 -0.07"/><geometry><cylinder radius="0.06" length="0.14"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="arm_joint_2" type="revolute">
    <parent link="arm_link_1"/><child link="arm_link_2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.97" upper="1.97" velocity="2.0" effort="100"/>
  </joint>
  <link name="arm_link_2">
    <visual><origin xyz="0 -0.204 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.055" length="0.408"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="arm_joint_3" type="revolute">
    <parent link="arm_link_2"/><child link="arm_link_3"/>
    <origin xyz="0 -0.408 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" velocity="2.0" effort="100"/>
  </joint>
  <link name="arm_link_3">
    <visual><geometry><cylinder radius="0.055" length="0.1"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="arm_joint_4" type="revolute">
    <parent link="arm_link_3"/><child link="arm_link_4"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.97" upper="1.97" velocity="2.0" effort="100"/>
  </joint>
  <link name="arm_link_4">
    <visual><origin xyz="0 -0.158 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.05" length="0.3165"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="arm_joint_5" type="revolute">
    <parent link="arm_link_4"/><child link="arm_link_5"/>
    <origin xyz="0 -0.3165 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" velocity="2.0" effort="100"/>
  </joint>
  <link name="arm_link_5">
    <visual><geometry><cylinder radius="0.05" length="0.09"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="arm_joint_6" type="revolute">
    <parent link="arm_link_5"/><child link="arm_link_6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.97" upper="1.97" velocity="2.0" effort="100"/>
  </joint>
  <link name="arm_link_6">
    <visual><origin xyz="0 -0.096 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.045" length="0.1927"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="arm_joint_7" type="revolute">
    <parent link="arm_link_6"/><child link="arm_link_7"/>
    <origin xyz="0 -0.1927 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" velocity="2.0" effort="100"/>
  </joint>
  <link name="arm_link_7">
    <visual><origin xyz="0 0 0.02"/><geometry><box size="0.08 0.08 0.04"/></geometry><material name="blue"/></visual>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="arm_link_7"/><child link="ee_link"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
  </joint>
  <link name="ee_link"/>
</robot>
