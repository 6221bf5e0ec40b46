# Loop closures of 2upr2pru.urdf (convention of Gepetto's example-parallel-robots),
# with pmstiff additions: flexible links and the design, SI units (m, Pa, rad).
name: 2upr2pru
urdf: 2upr2pru.urdf
closed_loop: [[platform, upr2_tip], [platform, pru3_tip], [platform, pru4_tip]]
type: [6D, 6D, 6D]
actuated: [upr1_p, upr2_p, pru3_p, pru4_p]
platform: platform
# paper Eq. 1: R = Ry(beta)·Rx(gamma), p = (z·tan(beta), 0, z)
task: {coordinates: [z, ry, rx], rotation_order: yxz}
flexible_links:
  upr1:
    from: upr1_B
    to: upr1_A
    tip: upr1_tip
    joints: [upr1_u1, upr1_u2, upr1_p, upr1_r]
    section: {shape: solid_circle, d: 0.05, shear_coefficient: 0.888641425389755}
    material: {E: 210000000000.0, G: 80000000000.0, nu: 0.33, density: 7850.0}
  upr2:
    from: upr2_B
    to: upr2_A
    tip: upr2_tip
    joints: [upr2_u1, upr2_u2, upr2_p, upr2_r]
    section: {shape: solid_circle, d: 0.05, shear_coefficient: 0.888641425389755}
    material: {E: 210000000000.0, G: 80000000000.0, nu: 0.33, density: 7850.0}
  pru3:
    from: pru3_B
    to: pru3_A
    tip: pru3_tip
    joints: [pru3_p, pru3_r, pru3_u1, pru3_u2]
    section: {shape: solid_circle, d: 0.05, shear_coefficient: 0.888641425389755}
    material: {E: 210000000000.0, G: 80000000000.0, nu: 0.33, density: 7850.0}
  pru4:
    from: pru4_B
    to: pru4_A
    tip: pru4_tip
    joints: [pru4_p, pru4_r, pru4_u1, pru4_u2]
    section: {shape: solid_circle, d: 0.05, shear_coefficient: 0.888641425389755}
    material: {E: 210000000000.0, G: 80000000000.0, nu: 0.33, density: 7850.0}
design:
  l1: 0.25
  l2: 0.4
  l3: 0.2
  l4: 0.32
  l: 0.67
  d: 0.05
  E: 210000000000.0
  G: 80000000000.0
  nu: 0.33
  h: 0.0
  z_range: [0.45, 0.75]
  beta_limit: 0.6981317007977318
  gamma_limit: 0.6981317007977318
  name: "Table 1 (paper)"
