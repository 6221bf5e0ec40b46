<?xml version="1.0"?>
<!-- 3-RPS example of docs/format.md section 5, SI units (m, rad).
     Three legs at 120 degrees: R on the base (axis tangent to the base circle), P along the leg
     (actuated), S at the platform. Leg 1 carries the platform through its S joint (leg1_s, a
     revolute placeholder that the YAML rebuilds as SPHERICAL); legs 2 and 3 end in a frame at
     their S centre (leg2_tip, leg3_tip), joined to the platform by 3d closures. -->
<robot name="rps">
  <link name="base"/>
  <!-- leg 1: R at 0.35 m from the centre, 0 deg; its local y axis is the tangent -->
  <joint name="leg1_r" type="revolute">
    <parent link="base"/><child link="leg1_lower"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_lower"/>
  <joint name="leg1_p" type="prismatic">
    <parent link="leg1_lower"/><child link="leg1_upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.3" upper="1.2" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_upper"/>
  <!-- leg1_upper slides along the leg; its origin is the S centre -->
  <joint name="leg1_tip_joint" type="fixed">
    <parent link="leg1_upper"/><child link="leg1_tip"/>
  </joint>
  <link name="leg1_tip"/>
  <!-- leg 2: R at 0.35 m from the centre, 120 deg; its local y axis is the tangent -->
  <joint name="leg2_r" type="revolute">
    <parent link="base"/><child link="leg2_lower"/>
    <origin xyz="-0.175 0.303109 0" rpy="0 0 2.0944"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="0"/>
  </joint>
  <link name="leg2_lower"/>
  <joint name="leg2_p" type="prismatic">
    <parent link="leg2_lower"/><child link="leg2_upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.3" upper="1.2" effort="0" velocity="0"/>
  </joint>
  <link name="leg2_upper"/>
  <!-- leg2_upper slides along the leg; its origin is the S centre -->
  <joint name="leg2_tip_joint" type="fixed">
    <parent link="leg2_upper"/><child link="leg2_tip"/>
  </joint>
  <link name="leg2_tip"/>
  <!-- leg 3: R at 0.35 m from the centre, 240 deg; its local y axis is the tangent -->
  <joint name="leg3_r" type="revolute">
    <parent link="base"/><child link="leg3_lower"/>
    <origin xyz="-0.175 -0.303109 0" rpy="0 0 4.18879"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="0"/>
  </joint>
  <link name="leg3_lower"/>
  <joint name="leg3_p" type="prismatic">
    <parent link="leg3_lower"/><child link="leg3_upper"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0.3" upper="1.2" effort="0" velocity="0"/>
  </joint>
  <link name="leg3_upper"/>
  <!-- leg3_upper slides along the leg; its origin is the S centre -->
  <joint name="leg3_tip_joint" type="fixed">
    <parent link="leg3_upper"/><child link="leg3_tip"/>
  </joint>
  <link name="leg3_tip"/>
  <!-- the S joint of leg 1 (rebuilt as SPHERICAL by the YAML) and the platform -->
  <joint name="leg1_s" type="revolute">
    <parent link="leg1_tip"/><child link="leg1_top"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="0" velocity="0"/>
  </joint>
  <link name="leg1_top"/>
  <!-- the platform frame at o, level when leg 1 is tilted by its home angle -->
  <joint name="platform_joint" type="fixed">
    <parent link="leg1_top"/><child link="platform"/>
    <origin xyz="-0.247093 0 0.0380143" rpy="0 0.152649 0"/>
  </joint>
  <link name="platform"/>
  <joint name="platform_s2_joint" type="fixed">
    <parent link="platform"/><child link="platform_s2"/>
    <origin xyz="-0.125 0.216506 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_s2"/>
  <joint name="platform_s3_joint" type="fixed">
    <parent link="platform"/><child link="platform_s3"/>
    <origin xyz="-0.125 -0.216506 0" rpy="0 0 0"/>
  </joint>
  <link name="platform_s3"/>
</robot>
