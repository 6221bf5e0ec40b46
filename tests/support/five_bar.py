"""A planar five-bar written from docs/format.md: base pivots A1, A2 = (∓A, 0), proximal links L1 to the
elbows, distal links L2 to the end point P; limb 1 carries the platform frame ``ee`` at P, limb 2's pin
``p2`` is welded to it. Each limb reaches P only within L1 + L2 of its pivot (the closed form of its reach)."""

from __future__ import annotations

import numpy as np

A, L1, L2 = 0.10, 0.20, 0.30
HOME = np.array([0.02, 0.35])
PIVOTS = np.array([[-A, 0.0], [A, 0.0]])


def _angles(P):
    """(proximal angle, distal angle) of each limb at P, limb 1 elbow out to the left, limb 2 to the right."""
    out = []
    for pivot, side in zip(PIVOTS, (1.0, -1.0)):
        d = P - pivot
        r = np.linalg.norm(d)
        t = np.arctan2(d[1], d[0]) + side * np.arccos((L1**2 + r**2 - L2**2) / (2 * L1 * r))
        B = pivot + L1 * np.array([np.cos(t), np.sin(t)])
        out.append((t, np.arctan2(P[1] - B[1], P[0] - B[0])))
    return out


def _revolute(name, parent, child, xyz):
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/><axis xyz="0 0 1"/><limit lower="-6.3" upper="6.3" effort="0" velocity="0"/>'
            f'</joint><link name="{child}"/>')


def _fixed(parent, child, xyz):
    return (f'<joint name="{child}_joint" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}"/></joint><link name="{child}"/>')


def texts(members_on: bool = True) -> tuple[str, str]:
    """(URDF, YAML) of the five-bar at HOME, actuator springs and steel tubes (``members_on=False``: rigid links)."""
    (t1, f1), (t2, f2) = _angles(HOME)
    urdf = ('<?xml version="1.0"?><robot name="five_bar"><link name="base"/>'
            + _revolute("act1", "base", "prox1", f"{-A} 0 0") + _fixed("prox1", "elbow1", f"{L1} 0 0")
            + _revolute("b1", "elbow1", "dist1", "0 0 0") + _fixed("dist1", "ee", f"{L2} 0 0")
            + _revolute("act2", "base", "prox2", f"{A} 0 0") + _fixed("prox2", "elbow2", f"{L1} 0 0")
            + _revolute("b2", "elbow2", "dist2", "0 0 0") + _fixed("dist2", "end2", f"{L2} 0 0")
            + _revolute("p2", "end2", "tip2", "0 0 0") + "</robot>")
    home = dict(act1=t1, b1=f1 - t1, act2=t2, b2=f2 - t2, p2=f1 - f2)
    members = "".join(f"    - {{name: {n}, from: {a}, to: {b}, section: tube, material: steel}}\n"
                      for n, a, b in (("prox1", "prox1", "elbow1"), ("dist1", "dist1", "ee"),
                                      ("prox2", "prox2", "elbow2"), ("dist2", "dist2", "end2")))
    beams = ("  materials: {steel: {E: 210.0e+9, nu: 0.3}}\n  sections: {tube: {shape: hollow_circle, d: 0.03, "
             "t: 0.003}}\n  members:\n" + members) if members_on else ""
    yaml = f"""name: five-bar
closed_loop: [[tip2, ee]]
type: [6d]
name_mot: [act1, act2]
platform: ee
task: {{coordinates: [x, y]}}
home: {{{", ".join(f"{k}: {float(v):.17e}" for k, v in home.items())}}}
elastic:
{beams}  actuators: {{act1: 2.0e+4, act2: 2.0e+4}}
"""
    return urdf, yaml
