name: 3-RPS example
urdf: rps.urdf
closed_loop: [[leg2_tip, platform_s2], [leg3_tip, platform_s3]]
type: [3d, 3d]
joint_name: [leg1_s]
joint_type: [SPHERICAL]
name_mot: [leg1_p, leg2_p, leg3_p]
platform: platform
task: {coordinates: [z, rx, ry], rotation_order: xyz}
home: {leg1_r: -0.1526, leg2_r: -0.1526, leg3_r: -0.1526,
       leg1_p: 0.6576, leg2_p: 0.6576, leg3_p: 0.6576}
elastic:
  materials: {steel: {E: 210.0e+9, nu: 0.3}}
  sections: {rod: {shape: solid_circle, d: 0.03}}
  members:
    - {name: leg1, from: leg1_lower, to: leg1_tip, section: rod, material: steel}
    - {name: leg2, from: leg2_lower, to: leg2_tip, section: rod, material: steel}
    - {name: leg3, from: leg3_lower, to: leg3_tip, section: rod, material: steel}
