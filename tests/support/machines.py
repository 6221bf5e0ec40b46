"""Tiny URDF + YAML generators of test machines (6-UPS, 3-RPS) in docs/format.md's format.

Each leg is a chain from the base; one leg (``root``) carries the platform through a spherical
joint (``joint_type: SPHERICAL``), the others end in a frame at their S centre joined to the
platform by a ``3d`` closure. The home configuration is exact (legs at their home lengths), so
``home`` in the YAML assembles in one step.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

E, NU, D = 210.0e9, 0.3, 0.02


def _rpy(R) -> str:
    r, p, y = Rotation.from_matrix(R).as_euler("xyz")
    return f"{float(r)!r} {float(p)!r} {float(y)!r}"


def _xyz(v) -> str:
    return " ".join(repr(float(c)) for c in v)


def _frame_z(d) -> np.ndarray:
    """A rotation whose z axis is along d."""
    z = d / np.linalg.norm(d)
    x = np.cross([0.0, 1.0, 0.0], z) if abs(z[1]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z], 1)


def _joint(name, kind, parent, child, xyz=(0, 0, 0), R=np.eye(3), axis=None):
    text = (f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_xyz(xyz)}" rpy="{_rpy(R)}"/>')
    if axis is not None:
        text += f'<axis xyz="{_xyz(axis)}"/>'
        if kind in ("revolute", "prismatic"):
            text += '<limit lower="-10" upper="10" effort="1" velocity="1"/>'
    return text + "</joint>\n"


def _link(name):
    return f'  <link name="{name}"/>\n'


def _platform_part(B, P, o, R_leg_home, root, n, platform_R=np.eye(3), platform_shift=(0, 0, 0)):
    """The S joint and the platform under the root leg, and the platform's closure frames."""
    # Platform frame at o + shift with orientation platform_R (world) at home; the root leg's
    # top frame has orientation R_leg_home at P[root].
    o_frame = o + np.asarray(platform_shift, float)
    text = _joint(f"leg{root}_s", "revolute", f"leg{root}_rod", f"leg{root}_top", axis=(0, 0, 1))
    text += _link(f"leg{root}_top")
    text += _joint("platform_mount", "fixed", f"leg{root}_top", "platform",
                   R_leg_home.T @ (o_frame - P[root]), R_leg_home.T @ platform_R)
    text += _link("platform")
    for i in range(n):
        if i == root:
            continue
        text += _joint(f"platform_s{i}_joint", "fixed", "platform", f"platform_s{i}",
                       platform_R.T @ (P[i] - o_frame))
        text += _link(f"platform_s{i}")
    return text


def ups6(root: int = 0, rb: float = 0.5, rp: float = 0.3, h: float = 0.8, d: float = D,
         platform_R=np.eye(3), platform_shift=(0.0, 0.0, 0.0), extra_elastic: str = "",
         spherical_base: bool = False, elastic: bool = True):
    """A Gough–Stewart platform: ``(urdf, yaml, geometry dict)``. Legs U–P–S (or S–P–S)."""
    ab = np.deg2rad([-10, 10, 110, 130, 230, 250])
    ap = np.deg2rad([-50, 50, 70, 170, 190, 290])
    B = np.stack([rb * np.cos(ab), rb * np.sin(ab), np.zeros(6)], 1)
    o = np.array([0.0, 0.0, h])
    P = o + np.stack([rp * np.cos(ap), rp * np.sin(ap), np.zeros(6)], 1)
    urdf = '<?xml version="1.0"?>\n<robot name="ups6">\n' + _link("base")
    homes, types = {}, []
    for i in range(6):
        Rl = _frame_z(P[i] - B[i])
        L = float(np.linalg.norm(P[i] - B[i]))
        urdf += _joint(f"leg{i}_u1", "revolute", "base", f"leg{i}_ua", B[i], Rl, (1, 0, 0)) + _link(f"leg{i}_ua")
        urdf += _joint(f"leg{i}_u2", "revolute", f"leg{i}_ua", f"leg{i}_cyl", axis=(0, 1, 0))
        urdf += _link(f"leg{i}_cyl")
        if spherical_base:
            types += [(f"leg{i}_u1", "FIXED"), (f"leg{i}_u2", "SPHERICAL")]
        urdf += _joint(f"leg{i}_p", "prismatic", f"leg{i}_cyl", f"leg{i}_rod", axis=(0, 0, 1)) + _link(f"leg{i}_rod")
        homes[f"leg{i}_p"] = L
        if i != root:
            urdf += _joint(f"leg{i}_tip_joint", "fixed", f"leg{i}_rod", f"leg{i}_tip") + _link(f"leg{i}_tip")
    R_root = _frame_z(P[root] - B[root])
    urdf += _platform_part(B, P, o, R_root, root, 6, platform_R, platform_shift) + "</robot>\n"
    closures = [[f"leg{i}_tip", f"platform_s{i}"] for i in range(6) if i != root]
    names = [f"leg{root}_s"] + [n for n, _ in types]
    kinds = ["SPHERICAL"] + [k for _, k in types]
    yaml = (f"name: 6-UPS test\nclosed_loop: {closures}\ntype: {['3d'] * 5}\n"
            f"name_mot: {[f'leg{i}_p' for i in range(6)]}\n"
            f"joint_name: {names}\njoint_type: {kinds}\n"
            "platform: platform\ntask: {coordinates: [x, y, z, rx, ry, rz]}\n"
            "home: {" + ", ".join(f"{k}: {v!r}" for k, v in homes.items()) + "}\n")
    if elastic:
        yaml += ("elastic:\n"
                 f"  materials: {{steel: {{E: {E!r}, nu: {NU!r}}}}}\n"
                 f"  sections: {{rod: {{shape: solid_circle, d: {d!r}}}}}\n"
                 "  members:\n" + "".join(
                     f"    - {{name: leg{i}, from: leg{i}_cyl, to: leg{i}_rod, section: rod, material: steel}}\n"
                     for i in range(6)) + extra_elastic)
    return urdf, yaml, {"B": B, "P": P, "o": o, "d": d}


def rps3(root: int = 0, rb: float = 0.35, rp: float = 0.25, h: float = 0.65, d: float = 0.03,
         extra_elastic: str = "", platform_shift=(0.0, 0.0, 0.0)):
    """The 3-RPS of docs/format.md section 5: ``(urdf, yaml, geometry dict)``."""
    th = np.deg2rad([0.0, 120.0, 240.0])
    B = np.stack([rb * np.cos(th), rb * np.sin(th), np.zeros(3)], 1)
    o = np.array([0.0, 0.0, h])
    P = o + np.stack([rp * np.cos(th), rp * np.sin(th), np.zeros(3)], 1)
    urdf = '<?xml version="1.0"?>\n<robot name="rps3">\n' + _link("base")
    homes = {}
    R_root = None
    for i in range(3):
        Rz = Rotation.from_euler("z", th[i]).as_matrix()
        phi = float(np.arctan2(rp - rb, h))                         # tilt about the tangent (local y)
        L = float(np.hypot(rp - rb, h))
        urdf += _joint(f"leg{i}_r", "revolute", "base", f"leg{i}_lower", B[i], Rz, (0, 1, 0))
        urdf += _link(f"leg{i}_lower")
        urdf += _joint(f"leg{i}_p", "prismatic", f"leg{i}_lower", f"leg{i}_rod", axis=(0, 0, 1))
        urdf += _link(f"leg{i}_rod")
        homes[f"leg{i}_r"], homes[f"leg{i}_p"] = phi, L
        if i != root:
            urdf += _joint(f"leg{i}_tip_joint", "fixed", f"leg{i}_rod", f"leg{i}_tip") + _link(f"leg{i}_tip")
        else:
            R_root = Rz @ Rotation.from_euler("y", phi).as_matrix()
    urdf += _platform_part(B, P, o, R_root, root, 3, platform_shift=platform_shift) + "</robot>\n"
    closures = [[f"leg{i}_tip", f"platform_s{i}"] for i in range(3) if i != root]
    yaml = (f"name: 3-RPS test\nclosed_loop: {closures}\ntype: [3d, 3d]\n"
            f"name_mot: {[f'leg{i}_p' for i in range(3)]}\n"
            f"joint_name: [leg{root}_s]\njoint_type: [SPHERICAL]\n"
            "platform: platform\ntask: {coordinates: [z, rx, ry], rotation_order: xyz}\n"
            "home: {" + ", ".join(f"{k}: {v!r}" for k, v in homes.items()) + "}\n"
            "elastic:\n"
            f"  materials: {{steel: {{E: {E!r}, nu: {NU!r}}}}}\n"
            f"  sections: {{rod: {{shape: solid_circle, d: {d!r}}}}}\n"
            "  members:\n" + "".join(
                f"    - {{name: leg{i}, from: leg{i}_lower, to: {f'leg{i}_tip' if i != root else f'leg{i}_rod'}, "
                "section: rod, material: steel}\n" for i in range(3)) + extra_elastic)
    R_axes = np.stack([[-np.sin(t), np.cos(t), 0.0] for t in th])
    return urdf, yaml, {"B": B, "P": P, "o": o, "d": d, "r_axes": R_axes}
