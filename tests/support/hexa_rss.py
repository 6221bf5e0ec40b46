"""A 6-RSS rotary hexapod written from docs/format.md: six base cranks (actuated revolutes about horizontal axes,
in pairs at 120° ± 12°), each a spherical joint to a steel rod, a spherical joint to the platform (120° ± 48°);
limb 1 carries the platform, the other rods' ends are welded to its points (3d closures). Each rod spins
freely about its own line (an idle motion). Its inverse kinematics in closed form (each crank tip on the
sphere about its platform point), the branch of the cranks near 0."""

from __future__ import annotations

import numpy as np
import yaml

RB, RP, ARM, Z0 = 0.20, 0.12, 0.06, 0.25


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation(rx, ry, rz) -> np.ndarray:
    """R_x(rx)·R_y(ry)·R_z(rz)."""
    cx, sx, cy, sy = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry)
    Rx = np.array([[1.0, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1.0, 0], [-sy, 0, cy]])
    return Rx @ Ry @ _rz(rz)


def geometry():
    """(crank pivots B, arm directions X at zero, crank axes Y, platform points P (platform frame), rod length)."""
    B, X, Y, P = [], [], [], []
    for k in range(3):
        for s in (1, -1):
            beta = np.radians(120 * k + 12 * s)
            Rc = _rz(beta + s * np.pi / 2)
            B.append([RB * np.cos(beta), RB * np.sin(beta), 0.0])
            X.append(Rc[:, 0])
            Y.append(Rc[:, 1])
            g = np.radians(120 * k + 48 * s)
            P.append([RP * np.cos(g), RP * np.sin(g), 0.0])
    B, X, Y, P = map(np.array, (B, X, Y, P))
    rod = float(np.linalg.norm(np.array([0, 0, Z0]) + P[0] - B[0] - ARM * X[0]))
    return B, X, Y, P, rod


def actuators(pose) -> np.ndarray | None:
    """The crank angles at ``pose`` (x, y, z, rx, ry, rz) on the branch near 0, None out of reach. A crank at
    angle a has its tip at B + ARM·(cos a·X − sin a·e_z)."""
    B, X, _, P, rod = geometry()
    Pw = np.asarray(pose[:3]) + P @ rotation(*pose[3:]).T
    d = Pw - B
    a_, b_ = np.einsum("ij,ij->i", d, X), -d[:, 2]
    e = (np.einsum("ij,ij->i", d, d) + ARM**2 - rod**2) / (2 * ARM)
    rho = np.hypot(a_, b_)
    if np.any(np.abs(e) > rho):
        return None
    phi, c = np.arctan2(b_, a_), np.arccos(e / rho)
    cands = (np.stack([phi + c, phi - c]) + np.pi) % (2 * np.pi) - np.pi
    return cands[np.argmin(np.abs(cands), axis=0), np.arange(6)]


def _f(v):
    return " ".join(repr(float(t)) for t in v)


def _rpy(R):
    """URDF rpy of R = Rz(y)·Ry(p)·Rx(r)."""
    return np.array([np.arctan2(R[2, 1], R[2, 2]), np.arcsin(-np.clip(R[2, 0], -1, 1)), np.arctan2(R[1, 0], R[0, 0])])


def _along(d):
    """A rotation whose z axis is along ``d``."""
    z = d / np.linalg.norm(d)
    x = np.cross([0.3, 0.5, 0.8], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def texts(ujoint: bool = False) -> tuple[str, str]:
    """(URDF, YAML): crank springs, steel tube rods as members, rigid cranks. ``ujoint``: each rod's joint at
    its crank is a universal joint whose axes are across the rod (no spin about it): the same machine without
    its idle motions."""
    B, X, Y, P, _ = geometry()
    o0 = np.array([0.0, 0.0, Z0])
    xml, closures, names, kinds = ['<?xml version="1.0"?><robot name="hexa_rss"><link name="base"/>'], [], [], []
    members = []
    rods = {}
    for i in range(6):
        n = i + 1
        rod = o0 + P[i] - B[i] - ARM * X[i]
        rods[i] = Rs = _along(rod) if ujoint else np.eye(3)
        xml.append(f'<joint name="crank{n}" type="revolute"><parent link="base"/><child link="crank{n}"/>'
                   f'<origin xyz="{_f(B[i])}"/><axis xyz="{_f(Y[i])}"/><limit lower="-1.5" upper="1.5" effort="0" '
                   f'velocity="0"/></joint><link name="crank{n}"/>'
                   f'<joint name="tip{n}_j" type="fixed"><parent link="crank{n}"/><child link="tip{n}"/>'
                   f'<origin xyz="{_f(ARM * X[i])}"/></joint><link name="tip{n}"/>'
                   f'<joint name="rod{n}_s" type="revolute"><parent link="tip{n}"/><child link="rod{n}"/>'
                   f'<origin xyz="0 0 0" rpy="{_f(_rpy(Rs))}"/><axis xyz="0 0 1"/>'
                   '<limit lower="-3" upper="3" effort="0" velocity="0"/></joint>'
                   f'<link name="rod{n}"/><joint name="end{n}_j" type="fixed"><parent link="rod{n}"/>'
                   f'<child link="end{n}"/><origin xyz="{_f(Rs.T @ rod)}"/></joint>'
                   f'<link name="end{n}"/>')
        names.append(f"rod{n}_s")
        kinds.append("UJOINT_XY" if ujoint else "SPHERICAL")
        members.append({"name": f"rod{n}", "from": f"rod{n}", "to": f"end{n}", "section": "rod", "material": "steel"})
        if i:
            closures.append([f"end{n}", f"p{n}"])
    xml.append('<joint name="top1" type="revolute"><parent link="end1"/><child link="top1"/><axis xyz="1 0 0"/>'
               '<limit lower="-3" upper="3" effort="0" velocity="0"/></joint><link name="top1"/>'
               f'<joint name="platform_j" type="fixed"><parent link="top1"/><child link="platform"/>'
               f'<origin xyz="{_f(-rods[0].T @ P[0])}" rpy="{_f(_rpy(rods[0].T))}"/></joint><link name="platform"/>')
    names.append("top1")
    kinds.append("SPHERICAL")
    for i in range(1, 6):
        xml.append(f'<joint name="p{i + 1}_j" type="fixed"><parent link="platform"/><child link="p{i + 1}"/>'
                   f'<origin xyz="{_f(P[i])}"/></joint><link name="p{i + 1}"/>')
    xml.append("</robot>")
    doc = {"name": "6-RSS", "urdf": "hexa_rss.urdf", "closed_loop": closures, "type": ["3d"] * 5,
           "joint_name": names, "joint_type": kinds, "name_mot": [f"crank{i + 1}" for i in range(6)],
           "platform": "platform", "task": {"coordinates": ["x", "y", "z", "rx", "ry", "rz"]},
           "elastic": {"actuators": {f"crank{i + 1}": 1.0e5 for i in range(6)},
                       "materials": {"steel": {"E": 2.1e11, "nu": 0.3}},
                       "sections": {"rod": {"shape": "hollow_circle", "d": 0.012, "t": 0.002}},
                       "members": members}}
    return "".join(xml), yaml.safe_dump(doc, sort_keys=False)
