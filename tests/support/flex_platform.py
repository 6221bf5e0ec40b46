"""A small 6-UPS written by hand for the flexible-platform tests (not a gallery machine).

The platform body hangs from the base on a free, unactuated PPP-RRR chain rooted at its centre,
so the star of platform members (centre → each S point) is a true star: every arm carries only
the frames at its own S point. Six U-P-S legs close on the platform with 3d closures. SI units.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

BASE_R, PLAT_R, HEIGHT = 0.5, 0.3, 0.6
LEG_D, ARM = 0.03, {"shape": "solid_circle", "d": 0.08}
STEEL = {"E": 210.0e9, "nu": 0.3}


def points():
    """Base points b_i and platform points p_i (home, platform frame at (0, 0, HEIGHT)), (6, 3)."""
    b, p = [], []
    for k in range(3):
        for s in (-1, 1):
            ab = np.radians(120 * k + s * 15)
            ap = np.radians(120 * k + s * 45)
            b.append([BASE_R * np.cos(ab), BASE_R * np.sin(ab), 0.0])
            p.append([PLAT_R * np.cos(ap), PLAT_R * np.sin(ap), 0.0])
    return np.array(b), np.array(p)


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def _joint(name, kind, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None):
    text = (f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_f(xyz)}" rpy="{_f(rpy)}"/>')
    if axis is not None:
        text += f'<axis xyz="{_f(axis)}"/><limit lower="-10" upper="10" effort="0" velocity="0"/>'
    return text + "</joint>\n"


def _link(name):
    return (f'  <link name="{name}"><inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" '
            f'iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>\n')


def texts(arm: bool = True) -> tuple[str, str, np.ndarray]:
    """(urdf, yaml, leg lengths): with ``arm`` the platform is a star of beams."""
    b, p = points()
    top = p + [0.0, 0.0, HEIGHT]
    urdf = ['<?xml version="1.0"?>\n<robot name="flex6ups">\n', _link("base")]
    chain = [("fx", "prismatic", (1, 0, 0)), ("fy", "prismatic", (0, 1, 0)), ("fz", "prismatic", (0, 0, 1)),
             ("frx", "revolute", (1, 0, 0)), ("fry", "revolute", (0, 1, 0)), ("frz", "revolute", (0, 0, 1))]
    parent = "base"
    for k, (name, kind, axis) in enumerate(chain):
        child = "platform" if k == 5 else f"{name}_link"
        urdf += [_joint(name, kind, parent, child, (0, 0, HEIGHT) if k == 0 else (0, 0, 0), axis=axis),
                 _link(child)]
        parent = child
    for i in range(6):
        urdf += [_joint(f"platform_s{i + 1}_joint", "fixed", "platform", f"platform_s{i + 1}", p[i]),
                 _link(f"platform_s{i + 1}")]
    lengths = np.linalg.norm(top - b, axis=1)
    for i in range(6):
        s = (top[i] - b[i]) / lengths[i]
        x = np.cross([0.0, 0.0, 1.0], s)
        x = x / np.linalg.norm(x) if np.linalg.norm(x) > 1e-9 else np.array([1.0, 0.0, 0.0])
        R = np.column_stack([x, np.cross(s, x), s])
        rpy = pin.rpy.matrixToRpy(R)
        n = f"leg{i + 1}"
        urdf += [_joint(f"{n}_u1", "revolute", "base", f"{n}_cross", b[i], rpy, (1, 0, 0)), _link(f"{n}_cross"),
                 _joint(f"{n}_u2", "revolute", f"{n}_cross", f"{n}_lower", axis=(0, 1, 0)), _link(f"{n}_lower"),
                 _joint(f"{n}_p", "prismatic", f"{n}_lower", f"{n}_tip", axis=(0, 0, 1)), _link(f"{n}_tip")]
    urdf.append("</robot>\n")
    home = ", ".join(f"leg{i + 1}_p: {float(lengths[i])!r}" for i in range(6))
    members = [f"    - {{name: leg{i + 1}, from: leg{i + 1}_lower, to: leg{i + 1}_tip, section: leg, material: steel}}"
               for i in range(6)]
    if arm:
        members += [f"    - {{name: arm{i + 1}, from: platform, to: platform_s{i + 1}, section: arm, material: steel}}"
                    for i in range(6)]
    yaml_text = "\n".join([
        "name: flexible-platform 6-UPS (test machine)",
        "closed_loop: [" + ", ".join(f"[leg{i + 1}_tip, platform_s{i + 1}]" for i in range(6)) + "]",
        "type: [" + ", ".join(["3d"] * 6) + "]",
        "name_mot: [" + ", ".join(f"leg{i + 1}_p" for i in range(6)) + "]",
        "platform: platform",
        f"home: {{{home}}}",
        "elastic:",
        f"  materials: {{steel: {{E: {STEEL['E']!r}, nu: {STEEL['nu']!r}}}}}",
        f"  sections: {{leg: {{shape: solid_circle, d: {LEG_D!r}}}, arm: {{shape: {ARM['shape']}, d: {ARM['d']!r}}}}}",
        "  members:", *members, ""])
    return "".join(urdf), yaml_text, lengths


def closed_form(arm: bool = True) -> np.ndarray:
    """K_M at home (6, 6) at the platform centre: each leg a line force through its S point,
    its compliance the leg's L/EA plus (with ``arm``) the arm's tip compliance along the leg,
    (s·a)²·ℓ/EA + (1 − (s·a)²)·(ℓ³/3EI + ℓ/kGA) for the arm of length ℓ along a."""
    b, p = points()
    top = p + [0.0, 0.0, HEIGHT]
    E, nu = STEEL["E"], STEEL["nu"]
    G = E / (2 * (1 + nu))
    k_shear = 6 * (1 + nu) / (7 + 6 * nu)
    A_leg = np.pi * LEG_D**2 / 4
    d = ARM["d"]
    A, I = np.pi * d**2 / 4, np.pi * d**4 / 64
    K = np.zeros((6, 6))
    for i in range(6):
        L = np.linalg.norm(top[i] - b[i])
        s = (top[i] - b[i]) / L
        c = L / (E * A_leg)
        if arm:
            ell = np.linalg.norm(p[i])
            a = p[i] / ell
            ca = float(s @ a) ** 2
            c += ca * ell / (E * A) + (1 - ca) * (ell**3 / (3 * E * I) + ell / (k_shear * G * A))
        w = np.concatenate([s, np.cross(p[i], s)])          # line through the S point, at o
        K += np.outer(w, w) / c
    return K
