"""Exechon-like 2UPR–SPR parallel kinematic machine; 3 DoF (z and two rotations of the platform).

Legs A and C are UPR: the first axes of their U joints are one line (the base x axis), so the two
legs stay in a plane that turns about it (angle rx); their second U axes and their R axes at the
platform are normal to that plane. Leg B is SPR: a spherical joint on the base, a prismatic
actuator, and a revolute joint at the platform whose axis is the platform's x' (the line of the
R joints of A and C), so leg B stays normal to x' (that fixes the parasitic x).

Numbers: Zoppi, Zlatanov & Molfino, "Kinematics Analysis of the Exechon Tripod", ASME IDETC 2010,
DETC2010-28668, Table 1 (metres by their magnitude). Where the table's symbols sit on the machine is
this module's reading: base joint centres A = (dA, 0, 0), C = (dC, 0, 0), B = (0, dB, 0) (the paper's
base frame turned by 90° about z: our x is its −y); the second U axis of leg A (C) offset by lA12
(lC12) from the first, in the legs' plane; platform frame x' along the R-joint line, y' normal to the
legs' plane; platform joints A' = (pA, 0, −hA), C' = (pC, 0, −hC), B' = (0, pB, 0); the spindle point
(0, hx, hz) in the platform frame. It was chosen among the sign and axis variants by the paper's
worked example (spindle point (0.02, 0.7, 1.02) m, strokes qA, qB, qC = 0.9122, 1.492, 1.633 m): leg
B's length is 1.4918 m and legs A and C are both 0.1293 m longer than their printed strokes (the
paper's strokes then count from an origin this reading does not know; here the actuator value is
the joint-centre distance). The home height is assumed.

The description: leg A carries the platform (U as two revolutes, P, R); leg C ends in a frame
welded to the platform by a ``6d`` closure, leg B (S as three revolutes, P, R) too. The machine is
overconstrained (the A–C loop is planar): the closures have two redundant rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DesignError
from ._description import Tree, X, Y, Z, check_params, frame_z, material, rot_y, sidecar, solid
from ._legs import STROKE, rx, ry, spherical, task_arrays

NAME = "exechon"
TASK = ("z", "rx", "ry")
ACTUATORS = ("a_p", "b_p", "c_p")


@dataclass(frozen=True)
class Params:
    """Geometry and elastic data of an Exechon-like 2UPR–SPR (SI units).

    Attributes:
        dA, dB, dC: base joint offsets (m); Zoppi et al. 2010 Table 1: −0.4434, 0.3455, 0.7798.
        lA12, lC12: offset between the two U axes of legs A and C (m); Table 1: 0.1023, 0.1523.
        pA, pB, pC: platform joint offsets (m); Table 1: −0.1523, 0.1324, 0.2523.
        hA, hC: platform joints of legs A and C below the platform plane (m); Table 1: 0.04, 0.023.
        hx, hz: spindle point (0, hx, hz) in the platform frame (m); Table 1: 0.2828, −0.2.
        home_height: platform centre height at home, legs' plane vertical (m); assumed 1.0.
        d: diameter of each leg's solid circular section (m); assumed, the paper's 50 mm.
        E: Young's modulus (Pa); assumed, the paper's steel 210 GPa.
        nu: Poisson's ratio; assumed 0.3.
    """

    dA: float = -0.4434
    dB: float = 0.3455
    dC: float = 0.7798
    lA12: float = 0.1023
    lC12: float = 0.1523
    pA: float = -0.1523
    pB: float = 0.1324
    pC: float = 0.2523
    hA: float = 0.04
    hC: float = 0.023
    hx: float = 0.2828
    hz: float = -0.2
    home_height: float = 1.0
    d: float = 0.05
    E: float = 210.0e9
    nu: float = 0.3

    def __post_init__(self) -> None:
        check_params(self, positive=("home_height", "d", "E"),
                     finite=("dA", "dB", "dC", "lA12", "lC12", "pA", "pB", "pC", "hA", "hC", "hx", "hz", "nu"))
        if self.dA == self.dC:
            raise DesignError(f"Params.dA = dC = {self.dA!r} m: expected two distinct U joint centres")


def home_task(params: Params = Params()) -> dict[str, float]:
    """Task coordinates of the home pose (m, rad)."""
    return {"z": params.home_height, "rx": 0.0, "ry": 0.0}


def platform_pose(params: Params, pose) -> tuple[np.ndarray, np.ndarray]:
    """Platform orientation ``(..., 3, 3)`` and centre ``(..., 3)`` (m) of task z (m), rx, ry (rad).

    R = Rx(rx)·Ry(ry); the centre lies in the legs' plane, o = (x0, −z·tan rx, z), and x0 keeps leg B
    normal to the platform's x' axis r = R·e_x: (o + R·B' − B)·r = 0, linear in x0 (coefficient r_x).

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
    """
    z, a, b = task_arrays(pose, TASK)
    R = rx(a) @ ry(b)
    o = np.stack([np.zeros_like(z), -z * np.tan(a), z], -1)
    r = R[..., :, 0]
    leg_b = o + R @ np.array([0.0, params.pB, 0.0]) - np.array([0.0, params.dB, 0.0])
    o[..., 0] = -np.einsum("...i,...i->...", leg_b, r) / r[..., 0]
    return R, o


def points(params: Params, R, o) -> dict[str, np.ndarray]:
    """Joint points (m, base frame) at a platform pose: base ends ``A, B, C`` (the second U axis for
    A and C), platform ends ``A', B', C'`` and the spindle point ``S``, each ``(..., 3)``."""
    a = np.arctan2(R[..., 2, 1], R[..., 1, 1])                  # the legs' plane turns with Rx(rx)
    n = np.stack([np.zeros_like(a), -np.sin(a), np.cos(a)], -1)   # Rx(a)·e_z, in the plane
    local = lambda v: o + R @ np.asarray(v, float)
    return {"A": np.array([params.dA, 0.0, 0.0]) + params.lA12 * n, "B": np.array([0.0, params.dB, 0.0]) + 0 * o,
            "C": np.array([params.dC, 0.0, 0.0]) + params.lC12 * n,
            "A'": local([params.pA, 0.0, -params.hA]), "B'": local([0.0, params.pB, 0.0]),
            "C'": local([params.pC, 0.0, -params.hC]), "S": local([0.0, params.hx, params.hz])}


def inverse_kinematics(params: Params, pose) -> np.ndarray:
    """Leg lengths |A A'|, |B B'|, |C C'| (m), ``(..., 3)`` in ``name_mot`` order (a_p, b_p, c_p).

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
    """
    P = points(params, *platform_pose(params, pose))
    return np.stack([np.linalg.norm(P[k + "'"] - P[k], axis=-1) for k in "ABC"], -1)


def generate(params: Params = Params()) -> tuple[str, str]:
    """URDF and YAML sidecar texts (deterministic) of the Exechon-like ``params``."""
    R0, o = platform_pose(params, home_task(params))
    P = points(params, R0, o)
    r = 0.5 * params.d
    tree = Tree("exechon", "Exechon-like 2UPR-SPR, SI units, written by pmstiff.machines.exechon; "
                "loops closed by its YAML sidecar")
    tree.base_visuals([Tree.rod((params.dA - 0.1, 0.0, 0.0), (params.dC + 0.1, 0.0, 0.0), 1.5 * r, "base"),
                       Tree.box((4 * r, 4 * r, 2 * r), (0.0, params.dB, -2 * r))])
    frames = {}
    for leg, d, l12 in (("a", params.dA, params.lA12), ("c", params.dC, params.lC12)):
        K = leg.upper()
        F = rot_y(np.arctan2(*(P[K + "'"] - P[K])[[0, 2]]))          # z along the leg, y normal to the plane
        length = float(np.linalg.norm(P[K + "'"] - P[K]))
        tree.joint(f"{leg}_u1", "revolute", "base", f"{leg}_yoke", np.eye(3), (d, 0.0, 0.0), axis=X,
                   visuals=[Tree.rod((0.0, 0.0, 0.0), (0.0, 0.0, l12), r) if l12 else Tree.sphere(1.3 * r)])
        tree.joint(f"{leg}_u2", "revolute", f"{leg}_yoke", f"{leg}_lower", F, P[K], axis=Y,
                   visuals=[Tree.cylinder(1.2 * r, 0.55 * length, (0.0, 0.0, 0.275 * length)),
                            Tree.cylinder(1.3 * r, 3 * r, R=frame_z(Y, Z), material="joint")])
        tree.joint(f"{leg}_p", "prismatic", f"{leg}_lower", f"{leg}_upper", F, P[K], axis=Z, home=length,
                   limit=(STROKE[0] * length, STROKE[1] * length),
                   visuals=[Tree.cylinder(0.7 * r, 0.55 * length, (0.0, 0.0, -0.275 * length), material="piston")])
        tree.fixed(f"{leg}_top_joint", f"{leg}_upper", f"{leg}_top", F, P[K + "'"])
        tree.joint(f"{leg}_r", "revolute", f"{leg}_upper", f"{leg}_end", F, P[K + "'"], axis=Y,
                   visuals=[Tree.cylinder(1.2 * r, 3 * r, R=frame_z(Y, Z), material="joint")])
        frames[leg] = F
    tree.fixed("platform_joint", "a_end", "platform", R0, o,
               visuals=[Tree.box((params.pC - params.pA + 0.1, 2 * params.pB + 0.1, 0.03), material="platform")])
    tree.fixed("tool_joint", "platform", "tool", R0, P["S"],
               visuals=[Tree.rod((0.0, -params.hx, -params.hz), (0.0, 0.0, 0.0), 0.8 * r, "piston")])
    tree.fixed("c_tip_joint", "c_end", "c_tip", frames["c"], P["C'"])
    tree.fixed("platform_c_joint", "platform", "platform_c", frames["c"], P["C'"])
    Fb = frame_z(P["B'"] - P["B"], R0[:, 0])                          # x along x': leg B ⟂ x' at home
    length_b = float(np.linalg.norm(P["B'"] - P["B"]))
    last = spherical(tree, "b", "base", Fb, P["B"],
                     visuals=[Tree.sphere(1.3 * r), Tree.cylinder(1.2 * r, 0.55 * length_b, (0.0, 0.0, 0.275 * length_b))])
    tree.joint("b_p", "prismatic", last, "b_upper", Fb, P["B"], axis=Z, home=length_b,
               limit=(STROKE[0] * length_b, STROKE[1] * length_b),
               visuals=[Tree.cylinder(0.7 * r, 0.55 * length_b, (0.0, 0.0, -0.275 * length_b), material="piston")])
    tree.fixed("b_top_joint", "b_upper", "b_top", Fb, P["B'"])
    tree.joint("b_r", "revolute", "b_upper", "b_end", Fb, P["B'"], axis=X,
               visuals=[Tree.cylinder(1.2 * r, 3 * r, R=frame_z(X, Z), material="joint")])
    tree.fixed("b_tip_joint", "b_end", "b_tip", Fb, P["B'"])
    tree.fixed("platform_b_joint", "platform", "platform_b", Fb, P["B'"])
    # leg B's sleeve is the last S link: its origin, the S centre, is the member's base end
    elastic = {"materials": {"steel": material(params.E, params.nu)}, "sections": {"rod": solid(params.d)},
               "members": [{"name": f"leg_{k}", "from": f"{k}_lower" if k != "b" else last, "to": f"{k}_top",
                            "section": "rod", "material": "steel"} for k in "abc"]}
    yaml_text = sidecar(
        "Exechon-like 2UPR-SPR (pmstiff gallery 'exechon'), SI units (m, rad, Pa).\n"
        "Numbers: Zoppi, Zlatanov & Molfino, DETC2010-28668, Table 1, in this generator's reading;\n"
        "home height, sections and material assumed.",
        "Exechon-like 2UPR-SPR", f"{NAME}.urdf", [("platform_c", "c_tip"), ("platform_b", "b_tip")], ["6d", "6d"], ACTUATORS,
        "platform", {"coordinates": list(TASK), "rotation_order": "xyz"}, tree.home, elastic)
    return tree.text(), yaml_text


__all__ = ["NAME", "TASK", "ACTUATORS", "Params", "home_task", "platform_pose", "points",
           "inverse_kinematics", "generate"]
