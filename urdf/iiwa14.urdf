<?xml version="1.0"?>
<!-- KUKA LBR iiwa 14 R820 written for the planner toolkit (scripts/make_iiwa14_urdf.py).
     Kinematics: exactly the standard D-H chain of Table 1 of Gong, Li and Zhang (IEEE
     Access 2019): link i's frame is D-H frame i-1 rotated by q_i about z, and
     iiwa_link_ee is D-H frame 7 (the flange). Joint limits of Table 1, velocity limits
     from KUKA's data sheet, collision geometry of primitive shapes of the real size. -->
<robot name="iiwa14">
  <link name="iiwa_link_0">
    <inertial><origin xyz="0 0 0"/><mass value="4.0"/><inertia ixx="0.0800" ixy="0" ixz="0" iyy="0.0800" iyz="0" izz="0.0400"/></inertial>
    <collision><origin xyz="0 0 0.075"/><geometry><cylinder radius="0.12" length="0.15"/></geometry></collision>
    <visual><origin xyz="0 0 0.075"/><geometry><cylinder radius="0.12" length="0.15"/></geometry></visual>
  </link>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 0 0"/><mass value="4.0"/><inertia ixx="0.0800" ixy="0" ixz="0" iyy="0.0800" iyz="0" izz="0.0400"/></inertial>
    <collision><origin xyz="0 0 0.255"/><geometry><cylinder radius="0.085" length="0.17"/></geometry></collision>
    <visual><origin xyz="0 0 0.255"/><geometry><cylinder radius="0.085" length="0.17"/></geometry></visual>
  </link>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0 0 0"/><mass value="3.9"/><inertia ixx="0.0780" ixy="0" ixz="0" iyy="0.0780" iyz="0" izz="0.0390"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.085"/></geometry></collision>
    <visual><origin xyz="0 0 0"/><geometry><sphere radius="0.085"/></geometry></visual>
    <collision><origin xyz="0 -0.08 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.075" length="0.16"/></geometry></collision>
    <visual><origin xyz="0 -0.08 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.075" length="0.16"/></geometry></visual>
  </link>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0 0"/><mass value="2.7"/><inertia ixx="0.0540" ixy="0" ixz="0" iyy="0.0540" iyz="0" izz="0.0270"/></inertial>
    <collision><origin xyz="0 0 0.21"/><geometry><cylinder radius="0.07" length="0.18"/></geometry></collision>
    <visual><origin xyz="0 0 0.21"/><geometry><cylinder radius="0.07" length="0.18"/></geometry></visual>
  </link>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0 0"/><mass value="1.7"/><inertia ixx="0.0340" ixy="0" ixz="0" iyy="0.0340" iyz="0" izz="0.0170"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.08"/></geometry></collision>
    <visual><origin xyz="0 0 0"/><geometry><sphere radius="0.08"/></geometry></visual>
    <collision><origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.07" length="0.14"/></geometry></collision>
    <visual><origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.07" length="0.14"/></geometry></visual>
  </link>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0 0 0"/><mass value="1.8"/><inertia ixx="0.0360" ixy="0" ixz="0" iyy="0.0360" iyz="0" izz="0.0180"/></inertial>
    <collision><origin xyz="0 0 0.225"/><geometry><cylinder radius="0.065" length="0.15"/></geometry></collision>
    <visual><origin xyz="0 0 0.225"/><geometry><cylinder radius="0.065" length="0.15"/></geometry></visual>
  </link>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0 0"/><mass value="0.3"/><inertia ixx="0.0060" ixy="0" ixz="0" iyy="0.0060" iyz="0" izz="0.0030"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.075"/></geometry></collision>
    <visual><origin xyz="0 0 0"/><geometry><sphere radius="0.075"/></geometry></visual>
  </link>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0"/><mass value="0.3"/><inertia ixx="0.0060" ixy="0" ixz="0" iyy="0.0060" iyz="0" izz="0.0030"/></inertial>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.052"/></geometry></collision>
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.052"/></geometry></visual>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/><child link="iiwa_link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/><child link="iiwa_link_2"/>
    <origin xyz="0 0 0.36" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/><child link="iiwa_link_3"/>
    <origin xyz="0 0 0.0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.7453292519943295"/>
  </joint>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/><child link="iiwa_link_4"/>
    <origin xyz="0 0 0.42" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.3089969389957472"/>
  </joint>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/><child link="iiwa_link_5"/>
    <origin xyz="0 0 0.0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110" velocity="2.2689280275926285"/>
  </joint>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/><child link="iiwa_link_6"/>
    <origin xyz="0 0 0.4" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40" velocity="2.356194490192345"/>
  </joint>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/><child link="iiwa_link_7"/>
    <origin xyz="0 0 0.0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="40" velocity="2.356194490192345"/>
  </joint>
  <link name="iiwa_link_ee"/>
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/><child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
  </joint>
</robot>
