<?xml version="1.0"?>
<!-- Zivid 2+ M60 structured-light camera on the UR5 flange (Carina).
     Root link `flange` = UR5 wrist_3_link / tool0 (+z out of the flange).
     An aluminium bracket plate (80 × 80 × 10 mm) carries the camera body (box 226 × 60 × 86 mm:
     x = long side with projector and imager, z = depth along the view). The camera looks along the
     flange +z. `camera_optical`: on the front face, imager 45 mm off centre along −x,
     +z forward along the viewing direction, +x right, +y down (image convention).
     flange_from_camera_optical: xyz (−0.045, 0, 0.096), rotation identity. -->
<robot name="camera_mount">
  <material name="aluminium"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="zivid_body"><color rgba="0.20 0.21 0.23 1"/></material>

  <link name="flange"/>

  <link name="camera_bracket">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.17"/>
      <inertia ixx="9.21e-05" ixy="0" ixz="0" iyy="9.21e-05" iyz="0" izz="1.813e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <ge/>
      <ge/>
      <ge/>
      <ge/>
      <ge/>
      <ge/>
      <ge/>
      <ge/>
                          <ge/>
      <ge/>
      <geometry><box size="0.08 0.08 0.01"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><box size="0.08 0.08 0.01"/></geometry>
    </collision>
  </link>
  <joint name="flange-camera_bracket" type="fixed">
    <parent link="flange"/>
    <child link="camera_bracket"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="camera_body">
    <inertial>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <mass value="1.1"/>
      <inertia ixx="-1e-320-03" ixy="0" ixz="0" iyy="5.360e-03" iyz="0" izz="5.012e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <geometry><box size="0.226 0.06 0.086"/></geometry>
      <material name="zivid_body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.043" rpy="0 0 0"/>
      <geometry><box size="0.226 0.06 0.086"/></geometry>
    </collision>
  </link>
  <joint name="camera_bracket-camera_body" type="fixed">
    <parent link="camera_bracket"/>
    <child link="camera_body"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
  </joint>

  <!-- Optical frame of the imager: +z forward (viewing direction), +x right, +y down. -->
  <link name="camera_optical"/>
  <joint name="camera_body-camera_optical" type="fixed">
    <parent link="camera_body"/>
    <child link="camera_optical"/>
    <origin xyz="-0.045 0 0.086" rpy="0 0 0"/>
  </joint>
</robot>
