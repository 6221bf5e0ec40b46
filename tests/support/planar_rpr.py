"""A planar 3-RPR written only from docs/format.md (no generator in pmstiff), and its in-plane
stiffness in closed form: each leg a two-force member of axial stiffness EA/L between pins."""

from __future__ import annotations

from pathlib import Path

import numpy as np

RB, RP, ALPHA = 0.5, 0.15, np.radians(60.0)       # base and platform circumradii (m), platform turn
THETA = np.radians([90.0, 210.0, 330.0])
D, E = 0.03, 210.0e9                              # steel rods (m, Pa)


def joints():
    """Base pins B (3, 2) and platform pins P (3, 2) at home (platform centre at the origin)."""
    B = np.c_[RB * np.cos(THETA), RB * np.sin(THETA)]
    P = np.c_[RP * np.cos(THETA + ALPHA), RP * np.sin(THETA + ALPHA)]
    return B, P


def write(folder: Path) -> Path:
    """rpr.urdf and rpr.yaml in ``folder``; the YAML's path."""
    B, P = joints()
    L0 = np.linalg.norm(P - B, axis=1)
    phi = np.arctan2((P - B)[:, 1], (P - B)[:, 0])
    f = lambda v: f"{v:.17g}"
    u = ['<?xml version="1.0"?>', '<robot name="rpr3">', '  <link name="base"/>']
    for i in range(3):
        n = f"leg{i + 1}"
        u += [f'  <joint name="{n}_r" type="revolute"><parent link="base"/><child link="{n}_lower"/>',
              f'    <origin xyz="{f(B[i, 0])} {f(B[i, 1])} 0" rpy="0 0 {f(phi[i])}"/><axis xyz="0 0 1"/>',
              '    <limit lower="-3" upper="3" effort="0" velocity="0"/></joint>', f'  <link name="{n}_lower"/>',
              f'  <joint name="{n}_p" type="prismatic"><parent link="{n}_lower"/><child link="{n}_tip"/>',
              '    <axis xyz="1 0 0"/><limit lower="0.1" upper="1.2" effort="0" velocity="0"/></joint>',
              f'  <link name="{n}_tip"/>',
              f'  <joint name="{n}_rp" type="revolute"><parent link="{n}_tip"/><child link="{n}_top"/>',
              '    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="0" velocity="0"/></joint>',
              f'  <link name="{n}_top"/>']
    # The platform hangs on leg 1's top, its frame at the centre with base axes at home.
    c, s = np.cos(-phi[0]), np.sin(-phi[0])
    o = [-(c * P[0, 0] - s * P[0, 1]), -(s * P[0, 0] + c * P[0, 1])]
    u += ['  <joint name="platform_joint" type="fixed"><parent link="leg1_top"/><child link="platform"/>',
          f'    <origin xyz="{f(o[0])} {f(o[1])} 0" rpy="0 0 {f(-phi[0])}"/></joint>', '  <link name="platform"/>']
    for i in (1, 2):
        u += [f'  <joint name="platform_p{i + 1}_joint" type="fixed"><parent link="platform"/>'
              f'<child link="platform_p{i + 1}"/>',
              f'    <origin xyz="{f(P[i, 0])} {f(P[i, 1])} 0" rpy="0 0 {f(phi[i])}"/></joint>',
              f'  <link name="platform_p{i + 1}"/>']
    (folder / "rpr.urdf").write_text("\n".join(u + ["</robot>"]) + "\n")
    members = "\n".join(f"    - {{name: leg{i}, from: leg{i}_lower, to: leg{i}_tip, section: rod, material: steel}}"
                        for i in (1, 2, 3))
    (folder / "rpr.yaml").write_text(f"""name: planar 3-RPR
urdf: rpr.urdf
closed_loop: [[leg2_top, platform_p2], [leg3_top, platform_p3]]
type: [6d, 6d]
name_mot: [leg1_p, leg2_p, leg3_p]
platform: platform
task: {{coordinates: [x, y, rz]}}
home: {{leg1_p: {float(L0[0])!r}, leg2_p: {float(L0[1])!r}, leg3_p: {float(L0[2])!r}}}
elastic:
  materials: {{steel: {{E: {E!r}, nu: 0.3}}}}
  sections: {{rod: {{shape: solid_circle, d: {D!r}}}}}
  members:
{members}
""")
    return folder / "rpr.yaml"


def in_plane_stiffness(x: float, y: float, rz: float) -> np.ndarray:
    """(3, 3) stiffness on (x, y, rz) at the platform centre: Jᵀ·diag(EA/L)·J, J's rows
    (s, (r × s)_z) with s the unit leg direction and r the platform pin from the centre."""
    B, P = joints()
    c, s = np.cos(rz), np.sin(rz)
    r = P @ np.array([[c, s], [-s, c]])                          # R(rz)·P_i, row-wise
    v = np.array([x, y]) + r - B
    L = np.linalg.norm(v, axis=1)
    u = v / L[:, None]
    J = np.c_[u, r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]]
    k = E * np.pi * D**2 / 4 / L
    return J.T @ (k[:, None] * J)
