<?xml version="1.0"?>
<!-- 3-RPS parallel manipulator, SI units, written by pmstiff.machines.rps; loops closed by its YAML sidecar -->
<robot name="rps_3">
  <material name="steel"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="piston"><color rgba="0.90 0.90 0.92 1"/></material>
  <material name="joint"><color rgba="0.85 0.33 0.10 1"/></material>
  <material name="base"><color rgba="0.30 0.30 0.32 1"/></material>
  <material name="platform"><color rgba="0.20 0.45 0.80 1"/></material>
  <link name="base">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="base_v0">
      <origin xyz="0.0 0.0 -0.03" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.4025" length="0.01"/></geometry>
      <material name="base"/>
    </visual>
  </link>
  <joint name="leg1_r" type="revolute">
    <parent link="base"/>
    <child link="leg1_lower"/>
    <origin xyz="0.35 0.0 0.0" rpy="-0.1526493283952651 0.0 1.5707963267948966"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg1_lower">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg1_lower_v0">
      <origin xyz="0.0 0.0 0.180853" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.025" length="0.361706"/></geometry>
      <material name="steel"/>
    </visual>
    <visual name="leg1_lower_v1">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -1.570796 -3.141593"/>
      <geometry><cylinder radius="0.03" length="0.075"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="leg1_p" type="prismatic">
    <parent link="leg1_lower"/>
    <child link="leg1_upper"/>
    <origin xyz="0.0 0.0 0.0" rpy="9.676161130534996e-18 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="0.26305892875931813" upper="1.1837651794169317" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg1_upper">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg1_upper_v0">
      <origin xyz="0.0 0.0 -0.180853" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.015" length="0.361706"/></geometry>
      <material name="piston"/>
    </visual>
  </link>
  <joint name="leg1_tip_joint" type="fixed">
    <parent link="leg1_upper"/>
    <child link="leg1_tip"/>
    <origin xyz="0.0 0.0 0.0" rpy="9.676161130534996e-18 0.0 0.0"/>
  </joint>
  <link name="leg1_tip">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg1_tip_v0">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="leg1_s1" type="revolute">
    <parent link="leg1_upper"/>
    <child link="leg1_s1_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="9.676161130534996e-18 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg1_s1_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="leg1_s2" type="revolute">
    <parent link="leg1_s1_link"/>
    <child link="leg1_s2_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="9.676161130534996e-18 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg1_s2_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="leg1_s3" type="revolute">
    <parent link="leg1_s2_link"/>
    <child link="leg1_s3_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="9.676161130534996e-18 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg1_s3_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="leg2_r" type="revolute">
    <parent link="base"/>
    <child link="leg2_lower"/>
    <origin xyz="-0.1749999999999999 0.30310889132455354 0.0" rpy="-0.15264932839526513 2.565123527293154e-17 -2.6179938779914944"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg2_lower">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg2_lower_v0">
      <origin xyz="0.0 0.0 0.180853" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.025" length="0.361706"/></geometry>
      <material name="steel"/>
    </visual>
    <visual name="leg2_lower_v1">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -1.570796 -3.141593"/>
      <geometry><cylinder radius="0.03" length="0.075"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="leg2_p" type="prismatic">
    <parent link="leg2_lower"/>
    <child link="leg2_upper"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.7756664259954227e-17 -9.181671260271758e-19 -1.9626281183960625e-17"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="0.26305892875931813" upper="1.1837651794169317" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg2_upper">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg2_upper_v0">
      <origin xyz="0.0 0.0 -0.180853" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.015" length="0.361706"/></geometry>
      <material name="piston"/>
    </visual>
  </link>
  <joint name="leg2_tip_joint" type="fixed">
    <parent link="leg2_upper"/>
    <child link="leg2_tip"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.7756664259954227e-17 -9.181671260271758e-19 -1.9626281183960625e-17"/>
  </joint>
  <link name="leg2_tip">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg2_tip_v0">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="leg3_r" type="revolute">
    <parent link="base"/>
    <child link="leg3_lower"/>
    <origin xyz="-0.17500000000000016 -0.30310889132455343 0.0" rpy="-0.15264932839526513 -2.9343837230361675e-18 -0.5235987755982994"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg3_lower">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg3_lower_v0">
      <origin xyz="0.0 0.0 0.180853" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.025" length="0.361706"/></geometry>
      <material name="steel"/>
    </visual>
    <visual name="leg3_lower_v1">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -1.570796 -3.141593"/>
      <geometry><cylinder radius="0.03" length="0.075"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="leg3_p" type="prismatic">
    <parent link="leg3_lower"/>
    <child link="leg3_upper"/>
    <origin xyz="0.0 0.0 0.0" rpy="9.998911355674686e-18 6.864525022238081e-20 8.011485520416569e-18"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="0.26305892875931813" upper="1.1837651794169317" effort="10000.0" velocity="1.0"/>
  </joint>
  <link name="leg3_upper">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg3_upper_v0">
      <origin xyz="0.0 0.0 -0.180853" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.015" length="0.361706"/></geometry>
      <material name="piston"/>
    </visual>
  </link>
  <joint name="leg3_tip_joint" type="fixed">
    <parent link="leg3_upper"/>
    <child link="leg3_tip"/>
    <origin xyz="0.0 0.0 0.0" rpy="9.998911355674686e-18 6.864525022238081e-20 8.011485520416569e-18"/>
  </joint>
  <link name="leg3_tip">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="leg3_tip_v0">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="platform_joint" type="fixed">
    <parent link="leg1_s3_link"/>
    <child link="platform"/>
    <origin xyz="0.0 0.2470929244126543 0.03801429606348526" rpy="0.0 0.1526493283952651 -1.5707963267948966"/>
  </joint>
  <link name="platform">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="platform_v0">
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.2875" length="0.02"/></geometry>
      <material name="platform"/>
    </visual>
  </link>
  <joint name="platform_s2_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_s2"/>
    <origin xyz="-0.12499999999999994 0.21650635094610968 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="platform_s2">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="platform_s3_joint" type="fixed">
    <parent link="platform"/>
    <child link="platform_s3"/>
    <origin xyz="-0.1250000000000001 -0.2165063509461096 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="platform_s3">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
</robot>
