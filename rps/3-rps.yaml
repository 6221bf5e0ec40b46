# 3-RPS parallel manipulator (pmstiff gallery '3-rps'), SI units (m, rad, Pa).
# Geometry: Nigatu & Kim, Appl. Sci. 11(10):4690 (2021); sections and material assumed.
name: 3-RPS
urdf: 3-rps.urdf
closed_loop:
- [leg2_tip, platform_s2]
- [leg3_tip, platform_s3]
type: [3d, 3d]
name_mot: [leg1_p, leg2_p, leg3_p]
platform: platform
task:
  coordinates: [z, rx, ry]
  rotation_order: xyz
home: {leg1_r: 0.0, leg1_p: 0.6576473218982953, leg1_s1: 0.0, leg1_s2: 0.0, leg1_s3: 0.0, leg2_r: 0.0,
  leg2_p: 0.6576473218982953, leg3_r: 0.0, leg3_p: 0.6576473218982953}
elastic:
  materials:
    steel: {E: 210000000000.0, nu: 0.3}
  sections:
    rod: {shape: solid_circle, d: 0.05}
  members:
  - {name: leg1, from: leg1_lower, to: leg1_tip, section: rod, material: steel}
  - {name: leg2, from: leg2_lower, to: leg2_tip, section: rod, material: steel}
  - {name: leg3, from: leg3_lower, to: leg3_tip, section: rod, material: steel}
x-tilt_limit: 0.6981317007977318
