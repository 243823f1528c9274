<?xml version="1.0"?>
<!-- Monopolar electrocautery mounted on the UR10e flange (Carina).
     Root link `flange` = UR10e wrist_3_link / tool0 (+z out of the flange).
     Holder (Ø40 × 80 mm) → straight shaft (Ø5 × 170 mm) → `tip_bend` frame (where a tool-bending
     deflection is applied) with the electrode tip segment (a Ø4 × 20 mm insulated sheath and the
     Ø0.8 × 5 mm bare needle) angled 20° about y →
     `tcp` at the electrode tip, +z along the electrode axis pointing out of the tip.
     flange_from_tcp: xyz (0.025 sin20°, 0, 0.25 + 0.025 cos20°), rotation Ry(20°). -->
<robot name="cautery_tool">
  <material name="holder_black"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="steel"><color rgba="0.80 0.80 0.82 1"/></material>
  <!-- The electrode's blue insulating coat: the colour the tool check finds it by (and the
       camera model's tool albedo). -->
  <material name="electrode"><color rgba="0.30 0.45 0.80 1"/></material>

  <link name="flange"/>

  <link name="cautery_holder">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="1.583e-04" ixy="0" ixz="0" iyy="1.583e-04" iyz="0" izz="5.0e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.08"/></geometry>
      <material name="holder_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="flange-cautery_holder" type="fixed">
    <parent link="flange"/>
    <child link="cautery_holder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="cautery_shaft">
    <inertial>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <mass value="0.026"/>
      <inertia ixx="6.27e-05" ixy="0" ixz="0" iyy="6.27e-05" iyz="0" izz="8.1e-08"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0025" length="0.17"/></geometry>
      <material name="steel"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.085" rpy="0 0 0"/>
      <geometry><cylinder radius="0.
025" length="0.17"/></geometry>
    </collision>
  </link>
  <joint name="cautery_holder-cautery_shaft" type="fixed">
    <parent link="cautery_holder"/>
    <child link="cautery_shaft"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
  </joint>

  <!-- Bend point: the angled tip segment starts here; deflections are applied to this frame. -->
  <link name="tip_bend">
    <inertial>
      <origin xyz="0 0 0.0125" rpy="0 0 0"/>
      <mass value="0.0025"/>
      <inertia ixx="1.33e-07" ixy="0" ixz="0" iyy="1.33e-07" iyz="0" izz="5.0e-09"/>
    </inertial>
    <!-- The insulated sheath (Ø4 × 20 mm), then the bare electrode needle (Ø0.8 × 5 mm: the
         cautery's electrode_radius_m and active_length_m) out to the tip. -->
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.002" length="0.02"/></geometry>
      <material name="electrode"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0004" length="0.005"/></geometry>
      <material name="electrode"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.002" length="0.02"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0004" length="0.005"/></geometry>
    </collision>
  </link>
  <joint name="cautery_shaft-tip_bend" type="fixed">
    <parent link="cautery_shaft"/>
    <child link="tip_bend"/>
    <origin xyz="0 0 0.17" rpy="0 0.3490658503988659 0"/>
  </joint>

  <!-- Tool centre point: the electrode tip, +z along the electrode pointing out of the tip. -->
  <link name="tcp"/>
  <joint name="tip_bend-tcp" type="fixed">
    <parent link="tip_bend"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.025" rpy="0 0 0"/>
  </joint>
</robot>
