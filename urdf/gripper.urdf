<?xml version="1.0"?>
<!-- Small passive gripper on a prismatic stage (Carina): it holds the tumor and retracts it to
     tension the tissue. Root link `gripper_base` (the rail, fixed in the cell); the carriage
     slides along +x (`gripper_stage_joint`, 0 … 40 mm: 0 = gripping position, +x = retracting);
     the carriage reaches past the rail's −x end to the jaws' outer face (no overhang beyond the
     jaws, so a tool can cut right next to them), where two box jaws (8 mm apart) hang down past
     the rail; `grip_point` is the centre between the jaw tips. -->
<robot name="gripper">
  <material name="rail_grey"><color rgba="0.45 0.45 0.48 1"/></material>
  <material name="jaw_white"><color rgba="0.92 0.92 0.90 1"/></material>

  <link name="gripper_base">
    <inertial>
      <origin xyz="0.03 0 0.01" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="3.5e-05" ixy="0" ixz="0" iyy="1.85e-04" iyz="0" izz="2.0e-04"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.08 0.03 0.02"/></geometry>
      <material name="rail_grey"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 0.01" rpy="0 0 0"/>
      <geometry><box size="0.08 0.03 0.02"/></geometry>
    </collision>
  </link>

  <link name="gripper_carriage">
    <inertial>
      <origin xyz="-0.01025 0 0.025" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.5e-06" ixy="0" ixz="0" iyy="3.5e-06" iyz="0" izz="5.0e-06"/>
    </inertial>
    <visual>
      <origin xyz="-0.01025 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.0455 0.025 0.01"/></geometry>
      <material name="rail_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.01025 0 0.025" rpy="0 0 0"/>
      <geometry><box size="0.0455 0.025 0.01"/></geometry>
    </collision>
  </link>
  <joint name="gripper_stage_joint" type="prismatic">
    <parent link="gripper_base"/>
    <child link="gripper_carriage"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.04" effort="20" velocity="0.01"/>
  </joint>

  <link name="gripper_jaw_left">
    <inertial>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.4e-07" ixy="0" ixz="0" iyy="5.5e-07" iyz="0" izz="3.4e-08"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><box size="0.006 0.004 0.025"/></geometry>
      <material name="jaw_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><box size="0.006 0.004 0.025"/></geometry>
    </collision>
  </link>
  <joint name="gripper_carriage-jaw_left" type="fixed">
    <parent link="gripper_carriage"/>
    <child link="gripper_jaw_left"/>
    <origin xyz="-0.03 0.004 0.02" rpy="0 0 0"/>
  </joint>

  <link name="gripper_jaw_right">
    <inertial>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="5.4e-07" ixy="0" ixz="0" iyy="5.5e-07" iyz="0" izz="3.4e-08"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><box size="0.006 0.004 0.025"/></geometry>
      <material name="jaw_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0125" rpy="0 0 0"/>
      <geometry><box size="0.006 0.004 0.025"/></geometry>
    </collision>
  </link>
  <joint name="gripper_carriage-jaw_right" type="fixed">
    <parent link="gripper_carriage"/>
    <child link="gripper_jaw_right"/>
    <origin xyz="-0.03 -0.004 0.02" rpy="0 0 0"/>
  </joint>

  <!-- Between the jaw tips. -->
  <link name="grip_point"/>
  <joint name="gripper_carriage-grip_point" type="fixed">
    <parent link="gripper_carriage"/>
    <child link="grip_point"/>
    <origin xyz="-0.03 0 -0.005" rpy="0 0 0"/>
  </joint>
</robot>
