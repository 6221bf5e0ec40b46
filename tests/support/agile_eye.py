"""A 3-RRR spherical wrist (an Agile Eye) written from docs/format.md: limb i a base revolute about e_i
(actuated), a proximal link, a revolute, a distal link and a revolute on the platform, every axis through
the centre C; 90° links. Limb 1 carries the platform, limbs 2 and 3 are welded to it (6d closures); task
rx, ry, rz. Its inverse kinematics in closed form (each limb's middle axis on two cones), one working mode."""

from __future__ import annotations

import numpy as np

C = np.array([0.0, 0.0, 0.25])
R = 0.1
U = np.eye(3)                                           # base axes u_i
V0 = np.eye(3)[[2, 0, 1]]                               # platform axes v_i at home


def rotation(rx, ry, rz) -> np.ndarray:
    """R_x(rx)·R_y(ry)·R_z(rz) (the task's xyz angles)."""
    def about(i, a):
        c, s = np.cos(a), np.sin(a)
        j, k = (i + 1) % 3, (i + 2) % 3
        M = np.eye(3)
        M[j, j], M[j, k], M[k, j], M[k, k] = c, -s, s, c
        return M
    return about(0, rx) @ about(1, ry) @ about(2, rz)


def _middle(u, v):
    """The middle axis w, 90° from both u and v, on the home working mode's side."""
    w = np.cross(v, u)
    return w / np.linalg.norm(w)


W0 = np.array([_middle(U[i], V0[i]) for i in range(3)])


def actuators(Rp: np.ndarray) -> np.ndarray:
    """The base joints' angles at platform rotation ``Rp`` on the home working mode."""
    out = []
    for i in range(3):
        w = _middle(U[i], Rp @ V0[i])
        out.append(np.arctan2(U[i] @ np.cross(W0[i], w), W0[i] @ w))
    return np.array(out)


def _f(x):
    return " ".join(repr(float(t)) for t in x)


def texts(members: bool = True) -> tuple[str, str]:
    """(URDF, YAML): actuator springs, aluminium rods as members (``members=False``: rigid links, so the
    platform is rigid in x, y, z); every link frame in base axes at home."""
    joints, links = [], ['<link name="base"/>']

    def joint(name, parent, child, xyz, axis=None):
        kind = "fixed" if axis is None else "revolute"
        extra = "" if axis is None else (f'<axis xyz="{_f(axis)}"/><limit lower="-6.3" upper="6.3" effort="0" '
                                         'velocity="0"/>')
        joints.append(f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                      f'<origin xyz="{_f(xyz)}"/>{extra}</joint>')
        links.append(f'<link name="{child}"/>')

    for i in range(3):
        n, tip = i + 1, "platform" if i == 0 else f"tip{i + 1}"
        pa, pb, pc = C + R * U[i], C + R * W0[i], C + R * V0[i]
        joint(f"a{n}", "base", f"prox{n}", pa, U[i])
        joint(f"b{n}", f"prox{n}", f"dist{n}", pb - pa, W0[i])
        joint(f"c{n}", f"dist{n}", tip, pc - pb, V0[i])
    pp = C + R * V0[0]
    joint("o_joint", "platform", "o", C - pp)
    for i in (1, 2):
        joint(f"plat{i + 1}_joint", "platform", f"plat{i + 1}", C + R * V0[i] - pp)
    urdf = '<?xml version="1.0"?><robot name="agile_eye">' + "".join(links + joints) + "</robot>"
    rods = "".join(f"    - {{name: prox{n}, from: prox{n}, to: dist{n}, section: rod, material: alu}}\n"
                      f"    - {{name: dist{n}, from: dist{n}, to: {'platform' if n == 1 else f'tip{n}'}, "
                      "section: rod, material: alu}\n" for n in (1, 2, 3))
    yaml = ("name: agile_eye\nurdf: agile_eye.urdf\nclosed_loop: [[tip2, plat2], [tip3, plat3]]\ntype: [6d, 6d]\n"
            "name_mot: [a1, a2, a3]\nplatform: o\ntask: {frame: o, coordinates: [rx, ry, rz]}\n"
            "elastic:\n  actuators: {a1: 2.0e4, a2: 3.0e4, a3: 5.0e4}\n")
    if members:
        yaml += ("  materials: {alu: {E: 7.0e10, nu: 0.33}}\n  sections: {rod: {shape: solid_circle, d: 0.012}}\n"
                 "  members:\n" + rods)
    return urdf, yaml
