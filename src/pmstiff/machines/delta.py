"""Delta robot with parallelogram forearms: three motors on the base turn three upper arms; each
forearm is a parallelogram of two rods (sub-loops) to the platform; 3 DoF, the platform's x, y, z
(it keeps its orientation).

Default geometry: the Autonox24 RL5-1450 industrial Delta as published by Alikoc, Sustr, Zitek,
Rehorik, Burget & Lomakin ("Motion Modelling and Simulation of a 5-Axis Industrial Delta Robot",
parameters in the authors' public repository): base circumradius 0.330 m, upper arm 0.420 m,
forearm 1.055 m, platform circumradius 0.125 m. The parallelogram width is not published: 0.14 m is
assumed (a measured 166.8 mm for a 1260 mm forearm, scaled). The home height is assumed.

The description: each rod has a U joint at the elbow (first axis parallel to the motor axis) and a
spherical joint at the platform. Rod a of arm 1 carries the platform through three revolutes; the
other five rods end in a frame joined to the platform by a ``3d`` closure (the S joint). A rod with
a U at one end cannot spin, so there is no idle motion. Members: each upper arm (shoulder to
elbow, spanning the motor) and each rod (U centre to S centre).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import UnreachablePoseError
from ._description import Tree, X, Y, check_params, frame_z, material, sidecar, solid
from ._legs import spherical, task_arrays

NAME = "delta"
TASK = ("x", "y", "z")
ACTUATORS = ("arm1_motor", "arm2_motor", "arm3_motor")
RODS = ("a", "b")


@dataclass(frozen=True)
class Params:
    """Geometry and elastic data of a Delta robot (SI units).

    Attributes:
        base_radius: centre to each motor axis (m); Autonox24 RL5-1450, 0.330.
        upper_arm: motor axis to elbow axis (m); Autonox24 RL5-1450, 0.420.
        forearm: rod length, U centre to S centre (m); Autonox24 RL5-1450, 1.055.
        platform_radius: platform centre to each wrist axis (m); Autonox24 RL5-1450, 0.125.
        width: parallelogram width, distance between a forearm's two rods (m); assumed 0.14.
        home_height: platform centre height at home, below the base (m, negative); assumed −1.0.
        d_arm: upper arm solid circular section diameter (m); assumed, the paper's 50 mm.
        d_rod: rod solid circular section diameter (m); assumed, the paper's 50 mm.
        E: Young's modulus (Pa); assumed, the paper's steel 210 GPa.
        nu: Poisson's ratio; assumed 0.3.
    """

    base_radius: float = 0.330
    upper_arm: float = 0.420
    forearm: float = 1.055
    platform_radius: float = 0.125
    width: float = 0.14
    home_height: float = -1.0
    d_arm: float = 0.05
    d_rod: float = 0.05
    E: float = 210.0e9
    nu: float = 0.3

    def __post_init__(self) -> None:
        check_params(self, positive=("base_radius", "upper_arm", "forearm", "platform_radius", "width",
                                     "d_arm", "d_rod", "E"), finite=("home_height", "nu"))


def home_task(params: Params = Params()) -> dict[str, float]:
    """Task coordinates of the home pose: platform on the axis (m)."""
    return {"x": 0.0, "y": 0.0, "z": params.home_height}


def arm_frames() -> np.ndarray:
    """(3, 3, 3) each arm's frame at its shoulder: columns radial u_i, tangent t_i (motor axis), z."""
    phi = 2 * np.pi / 3 * np.arange(3)
    u = np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], -1)
    t = np.stack([-np.sin(phi), np.cos(phi), np.zeros(3)], -1)
    return np.stack([u, t, np.tile([0.0, 0.0, 1.0], (3, 1))], -1)


def inverse_kinematics(params: Params, pose) -> np.ndarray:
    """Motor angles θ_i (rad, positive arm down), ``(..., 3)`` in ``name_mot`` order, for x, y, z (m).

    In arm i's frame the wrist axis centre relative to the shoulder is w = (o·u_i + r − R, o·t_i, o_z);
    the elbow is a·(cos θ, 0, −sin θ) and |elbow − w| = forearm gives
    w_x·cos θ − w_z·sin θ = (a² + |w|² − b²)/(2a), solved as ρ·cos(θ + δ); of the two roots the one
    with the elbow outside the shoulder–wrist line (the usual knee-out branch).

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
        UnreachablePoseError: an arm cannot reach (names the arm).
    """
    x, y, z = task_arrays(pose, TASK)
    o = np.stack([x, y, z], -1)
    A = arm_frames()
    a, b = params.upper_arm, params.forearm
    w = np.einsum("kij,...i->...kj", A, o) + np.array([params.platform_radius - params.base_radius, 0.0, 0.0])
    K = (a**2 + np.sum(w**2, -1) - b**2) / (2 * a)
    rho = np.hypot(w[..., 0], w[..., 2])
    ratio = K / rho
    if (np.abs(ratio) > 1).any():
        arm = int(np.argwhere(np.abs(ratio) > 1)[0][-1]) + 1
        raise UnreachablePoseError(f"delta arm{arm}: pose {dict(pose)!r} is out of reach "
                                   f"(upper arm {a!r} m, forearm {b!r} m)")
    delta = np.arctan2(w[..., 2], w[..., 0])
    roots = np.stack([-delta + np.arccos(ratio), -delta - np.arccos(ratio)], -1)
    elbow_x, elbow_z = a * np.cos(roots), -a * np.sin(roots)
    outside = w[..., 0, None] * elbow_z - w[..., 2, None] * elbow_x > 0
    theta = np.where(outside[..., 0], roots[..., 0], roots[..., 1])
    return (theta + np.pi) % (2 * np.pi) - np.pi


def generate(params: Params = Params()) -> tuple[str, str]:
    """URDF and YAML sidecar texts (deterministic) of the Delta ``params``."""
    home = home_task(params)
    o = np.array([home["x"], home["y"], home["z"]])
    theta = inverse_kinematics(params, home)
    A = arm_frames()
    ra, rr, half = 0.5 * params.d_arm, 0.5 * params.d_rod, 0.5 * params.width
    tree = Tree("delta", "Delta robot with parallelogram forearms, SI units, written by pmstiff.machines.delta; "
                "loops closed by its YAML sidecar")
    tree.base_visuals([Tree.cylinder(1.3 * params.base_radius, 0.03, (0.0, 0.0, 0.06), material="base")])
    tops, bottoms = {}, {}
    for i in range(3):
        arm, Ai = f"arm{i + 1}", A[i]
        shoulder = params.base_radius * Ai[:, 0]
        tree.fixed(f"{arm}_shoulder_joint", "base", f"{arm}_shoulder", Ai, shoulder,
                   visuals=[Tree.box((0.12, 0.12, 0.08), (0.0, 0.0, 0.04))])
        Ru = Ai @ np.array([[np.cos(theta[i]), 0, np.sin(theta[i])], [0, 1, 0], [-np.sin(theta[i]), 0, np.cos(theta[i])]])
        tree.joint(f"{arm}_motor", "revolute", f"{arm}_shoulder", f"{arm}_upper", Ai, shoulder, axis=Y,
                   home=theta[i], visuals=[Tree.rod((0.0, 0.0, 0.0), (params.upper_arm, 0.0, 0.0), ra),
                                           Tree.rod((params.upper_arm, -half, 0.0), (params.upper_arm, half, 0.0),
                                                    0.8 * ra, "joint")])
        elbow = shoulder + Ru @ [params.upper_arm, 0.0, 0.0]
        tree.fixed(f"{arm}_elbow_joint", f"{arm}_upper", f"{arm}_elbow", Ru, elbow)
        wrist = o + params.platform_radius * Ai[:, 0]
        for sign, rod in zip((1.0, -1.0), RODS):
            name = f"{arm}{rod}"
            top, bottom = elbow + sign * half * Ai[:, 1], wrist + sign * half * Ai[:, 1]
            F = frame_z(bottom - top, Ai[:, 1])
            tree.joint(f"{name}_u1", "revolute", f"{arm}_upper", f"{name}_cross", F, top, axis=X,
                       visuals=[Tree.sphere(1.2 * rr)])
            tree.joint(f"{name}_u2", "revolute", f"{name}_cross", f"{name}_rod", F, top, axis=Y,
                       visuals=[Tree.cylinder(rr, params.forearm, (0.0, 0.0, params.forearm / 2))])
            tree.fixed(f"{name}_tip_joint", f"{name}_rod", f"{name}_tip", F, bottom,
                       visuals=[Tree.sphere(1.2 * rr)])
            tops[name], bottoms[name] = F, bottom
    last = spherical(tree, "arm1a", "arm1a_rod", tops["arm1a"], bottoms["arm1a"])
    tree.fixed("platform_joint", last, "platform", np.eye(3), o,
               visuals=[Tree.cylinder(1.25 * params.platform_radius, 0.03, material="platform")])
    closures = []
    for name, bottom in bottoms.items():
        if name != "arm1a":
            tree.fixed(f"platform_{name}_joint", "platform", f"platform_{name}", np.eye(3), bottom)
            closures.append((f"{name}_tip", f"platform_{name}"))
    members = [{"name": f"arm{i}", "from": f"arm{i}_shoulder", "to": f"arm{i}_elbow", "section": "arm",
                "material": "steel"} for i in (1, 2, 3)]
    members += [{"name": f"rod{name[3:]}", "from": f"{name}_rod", "to": f"{name}_tip", "section": "rod",
                 "material": "steel"} for name in bottoms]
    elastic = {"materials": {"steel": material(params.E, params.nu)},
               "sections": {"arm": solid(params.d_arm), "rod": solid(params.d_rod)}, "members": members}
    yaml_text = sidecar(
        "Delta robot with parallelogram forearms (pmstiff gallery 'delta'), SI units (m, rad, Pa).\n"
        "Geometry: Autonox24 RL5-1450 (Alikoc et al.); parallelogram width, home height, sections and\n"
        "material assumed.",
        "Delta (parallelogram forearms)", f"{NAME}.urdf", closures, ["3d"] * len(closures), ACTUATORS, "platform",
        {"coordinates": list(TASK), "rotation_order": "xyz"}, tree.home, elastic)
    return tree.text(), yaml_text


__all__ = ["NAME", "TASK", "ACTUATORS", "Params", "home_task", "arm_frames", "inverse_kinematics", "generate"]
