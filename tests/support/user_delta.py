"""A Delta written only from docs/format.md, the way a user exports one from CAD at its home pose
(no generator in pmstiff), and its stiffness in closed form, leg by leg.

The spelling differs from the gallery's on purpose: each upper-arm member runs from the arm
link's own origin (on the motor axis, on the arm's body) to a fixed ``elbow`` frame on the same
body, and each parallelogram rod hangs from a fixed frame that is a URDF child of ``elbow``, at
±w/2 along the elbow axis (docs/format.md 3.1). The platform hangs from rod 1a through a
spherical joint (``joint_type: SPHERICAL``); the other five rods close on it with ``3d`` closures.

Closed form: a rod with a U joint at one end and an S joint at the other transmits only a force
along its line, so a leg passes the 2-D space of wrenches W = [w_a, w_b] (unit line forces of its
rods, at o), through its two rods (b/EA each) in series with the upper arm, a Timoshenko
cantilever clamped at the locked motor and loaded through the rigid elbow crossbar:
C_L = (b/EA)·I + Wᵀ·C_arm·W and K_M = Σ W·C_L⁻¹·Wᵀ.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

A_BASE, A_ARM, B_ROD, R_PLAT, W = 0.330, 0.420, 1.055, 0.125, 0.14     # m (the gallery's Delta)
D_ARM, D_ROD, E, NU = 0.05, 0.03, 2.1e11, 0.3
PHI = 2 * np.pi / 3 * np.arange(3)


def _frames(i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Arm i's radial u, tangent t (the motor axis) and z, base axes."""
    return (np.array([np.cos(PHI[i]), np.sin(PHI[i]), 0.0]), np.array([-np.sin(PHI[i]), np.cos(PHI[i]), 0.0]),
            np.array([0.0, 0.0, 1.0]))


def _Ry(t: float) -> np.ndarray:
    return np.array([[np.cos(t), 0.0, np.sin(t)], [0.0, 1.0, 0.0], [-np.sin(t), 0.0, np.cos(t)]])


def geometry(o) -> dict:
    """Home geometry for the platform centre at ``o``: shoulders, elbows, arm frames, rod ends."""
    o = np.asarray(o, float)
    out = {"S": [], "E": [], "R": [], "top": {}, "bottom": {}}
    for i in range(3):
        u, t, z = _frames(i)
        w = np.array([(o @ u) + R_PLAT - A_BASE, o @ t, o @ z])       # wrist centre from the shoulder
        k = (A_ARM**2 + w @ w - B_ROD**2) / (2 * A_ARM)
        rho, delta = np.hypot(w[0], w[2]), np.arctan2(w[2], w[0])
        roots = [-delta + s * np.arccos(k / rho) for s in (1.0, -1.0)]
        theta = max(roots, key=lambda th: w[0] * (-np.sin(th)) - w[2] * np.cos(th))   # knee out
        Ra = np.c_[u, t, z] @ _Ry(theta)
        S = A_BASE * u
        Eb = S + Ra @ [A_ARM, 0.0, 0.0]
        out["S"].append(S), out["E"].append(Eb), out["R"].append(Ra)
        for sign, r in ((1.0, "a"), (-1.0, "b")):
            out["top"][f"{i + 1}{r}"] = Eb + sign * W / 2 * t
            out["bottom"][f"{i + 1}{r}"] = o + R_PLAT * u + sign * W / 2 * t
    return out


def _origin(R: np.ndarray, p) -> str:
    """URDF <origin> of a child frame R, p given in its parent's frame."""
    rpy = (np.arctan2(R[2, 1], R[2, 2]), np.arcsin(-np.clip(R[2, 0], -1, 1)), np.arctan2(R[1, 0], R[0, 0]))

    def f(v):
        return " ".join(f"{x:.17g}" for x in v)

    return f'<origin xyz="{f(p)}" rpy="{f(rpy)}"/>'


def _rod_frame(top, bottom, t) -> np.ndarray:
    z = (bottom - top) / np.linalg.norm(bottom - top)
    x = t - (t @ z) * z
    x /= np.linalg.norm(x)
    return np.c_[x, np.cross(z, x), z]


def texts(home=(0.0, 0.0, -1.0), arm_members: bool = True, masses: bool = False) -> tuple[str, str]:
    """URDF and YAML of the Delta assembled at q = 0 at the platform centre ``home`` (m).

    ``masses``: the elbow crossbar halves (the links ``rodKr_top``, 1.5 kg each) and the platform
    (4 kg) get URDF inertials.
    """
    g = geometry(home)
    o = np.asarray(home, float)
    j = []

    def joint(name, kind, parent, child, R_parent, p_parent, R_child, p_child, axis=None):
        lim = '<limit lower="-3.1" upper="3.1" effort="0" velocity="0"/>' if kind == "revolute" else ""
        ax = f'<axis xyz="{axis[0]:.17g} {axis[1]:.17g} {axis[2]:.17g}"/>' if axis is not None else ""
        j.append(f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
                 f'{_origin(R_parent.T @ R_child, R_parent.T @ (p_child - p_parent))}{ax}{lim}</joint>')
        mass = 1.5 if child.endswith("_top") else 4.0 if child == "platform" else 0.0
        if masses and mass:
            j.append(f'  <link name="{child}"><inertial><mass value="{mass}"/><origin xyz="0 0 0"/>'
                     '<inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>')
        else:
            j.append(f'  <link name="{child}"/>')

    I3, zero = np.eye(3), np.zeros(3)
    for i in range(3):
        n, Ra, S, Eb = f"arm{i + 1}", g["R"][i], g["S"][i], g["E"][i]
        t = _frames(i)[1]
        joint(f"{n}_motor", "revolute", "base", n, I3, zero, Ra, S, axis=(0, 1, 0))
        joint(f"{n}_elbow_joint", "fixed", n, f"{n}_elbow", Ra, S, Ra, Eb)
        for r in "ab":
            k = f"{i + 1}{r}"
            top, bottom = g["top"][k], g["bottom"][k]
            F = _rod_frame(top, bottom, t)
            joint(f"rod{k}_top_joint", "fixed", f"{n}_elbow", f"rod{k}_top", Ra, Eb, Ra, top)
            joint(f"rod{k}_u1", "revolute", f"rod{k}_top", f"rod{k}_cross", Ra, top, F, top, axis=(1, 0, 0))
            joint(f"rod{k}_u2", "revolute", f"rod{k}_cross", f"rod{k}", F, top, F, top, axis=(0, 1, 0))
            joint(f"rod{k}_tip_joint", "fixed", f"rod{k}", f"rod{k}_tip", F, top, F, bottom)
            if k == "1a":
                joint("platform_s", "fixed", "rod1a_tip", "platform_body", F, bottom, I3, bottom)
                joint("platform_joint", "fixed", "platform_body", "platform", I3, bottom, I3, o)
    for k, bottom in g["bottom"].items():
        if k != "1a":
            joint(f"platform_{k}_joint", "fixed", "platform", f"platform_{k}", I3, o, I3, bottom)
    urdf = "\n".join(['<?xml version="1.0"?>', '<robot name="my_delta">', '  <link name="base"/>', *j,
                      "</robot>"]) + "\n"
    rods = [k for k in g["bottom"]]
    members = [f"    - {{name: rod{k}, from: rod{k}, to: rod{k}_tip, section: rod, material: steel}}" for k in rods]
    if arm_members:
        members += [f"    - {{name: arm{i}, from: arm{i}, to: arm{i}_elbow, section: arm, material: steel}}"
                    for i in (1, 2, 3)]
    closures = ", ".join(f"[rod{k}_tip, platform_{k}]" for k in rods if k != "1a")
    yaml = f"""name: my delta
closed_loop: [{closures}]
type: [{", ".join(["3d"] * 5)}]
joint_name: [platform_s]
joint_type: [SPHERICAL]
name_mot: [arm1_motor, arm2_motor, arm3_motor]
platform: platform
task: {{coordinates: [x, y, z]}}
elastic:
  materials:
    steel: {{E: {E:.6e}, nu: {NU}}}
  sections:
    arm: {{shape: solid_circle, d: {D_ARM}}}
    rod: {{shape: solid_circle, d: {D_ROD}}}
  members:
""" + "\n".join(members) + "\n"
    return urdf, yaml


def write(folder: Path, **kw) -> Path:
    """my_delta.urdf and my_delta.yaml in ``folder``; the YAML's path."""
    urdf, yaml = texts(**kw)
    (folder / "my_delta.urdf").write_text(urdf)
    (folder / "my_delta.yaml").write_text("urdf: my_delta.urdf\n" + yaml)
    return folder / "my_delta.yaml"


def _cross(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def cantilever_compliance(S, Eb, R, o, d: float, E_: float = E, nu: float = NU) -> np.ndarray:
    """(6, 6) compliance at o, base axes, of a solid round Timoshenko cantilever clamped at S, loaded at Eb.

    ``R``: columns are the beam's axis, then two section axes (base axes).
    """
    a = float(np.linalg.norm(Eb - S))
    G = E_ / (2 * (1 + nu))
    A, I = np.pi * d**2 / 4, np.pi * d**4 / 64
    ks = 6 * (1 + nu) / (7 + 6 * nu)                                 # Cowper, solid circle
    bend, shear, couple = a**3 / (3 * E_ * I), a / (ks * G * A), a**2 / (2 * E_ * I)
    C = np.zeros((6, 6))                                             # local (f; m) -> (δ; φ) at the tip
    C[0, 0] = a / (E_ * A)
    C[1, 1] = C[2, 2] = bend + shear
    C[3, 3] = a / (G * 2 * I)
    C[4, 4] = C[5, 5] = a / (E_ * I)
    C[1, 5] = C[5, 1] = couple
    C[2, 4] = C[4, 2] = -couple
    X = np.kron(np.eye(2), R)
    C_tip = X @ C @ X.T
    T = np.eye(6)
    T[3:, :3] = _cross(o - Eb)                                        # wrench at o -> wrench at the tip
    return T.T @ C_tip @ T


def stiffness(o, arms: bool = True) -> np.ndarray:
    """K_M (6, 6) at the platform centre o, base axes, in closed form (module docstring)."""
    g = geometry(o)
    o = np.asarray(o, float)
    k_rod = E * np.pi * D_ROD**2 / 4 / B_ROD
    K = np.zeros((6, 6))
    for i in range(3):
        cols = []
        for r in "ab":
            top, bottom = g["top"][f"{i + 1}{r}"], g["bottom"][f"{i + 1}{r}"]
            u = (bottom - top) / np.linalg.norm(bottom - top)
            cols.append(np.r_[u, np.cross(bottom - o, u)])
        Wl = np.array(cols).T
        C = np.eye(2) / k_rod
        if arms:
            C = C + Wl.T @ cantilever_compliance(g["S"][i], g["E"][i], g["R"][i], o, D_ARM) @ Wl
        K += Wl @ np.linalg.solve(C, Wl.T)
    return K
