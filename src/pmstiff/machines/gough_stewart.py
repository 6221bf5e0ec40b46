"""6-UPS Gough–Stewart platform: six legs, each a U joint on the base, a prismatic actuator and a
spherical joint on the platform; 6 DoF.

Default geometry: the MathWorks Simscape Multibody Stewart platform demo (a demo geometry, not a
product): base radius 3.0 m, top radius 1.0 m, base joints at 120°·i ± 2.5°, top joints at
120°·i + 60° ± 10°, home height 2.0 m (home leg length 3.1538 m). ``scale`` shrinks every length
(``scale=0.2`` is the size of a machining hexapod, an assumption, not a product).

The description: leg 1 carries the platform through three revolutes at its S centre; legs 2–6 end
in a frame at their S centre that a ``3d`` closure joins to the platform's joint point (the S
joint is the closure). No leg can spin about its axis, so the machine has no idle motion.
Each leg is one flexible member from the U centre to the S centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._description import (
    Tree,
    actuator_springs,
    check_optional_positive,
    check_params,
    material,
    rotation_xyz,
    sidecar,
    solid,
)
from ._legs import rx, ry, rz, spherical, task_arrays, u_p_leg

NAME = "6-ups"
TASK = ("x", "y", "z", "rx", "ry", "rz")
ACTUATORS = tuple(f"leg{i}_p" for i in range(1, 7))


@dataclass(frozen=True)
class Params:
    """Geometry and elastic data of a 6-UPS platform (SI units).

    Attributes:
        base_radius: radius of the base joint circle (m); MathWorks demo, 3.0.
        top_radius: radius of the platform joint circle (m); MathWorks demo, 1.0.
        base_half_angle: base joint pairs at 120°·i ± this (rad); MathWorks demo, 2.5°.
        top_half_angle: top joint pairs at 120°·i + 60° ± this (rad); MathWorks demo, 10°.
        home_height: platform height at home, platform parallel to the base (m); MathWorks demo, 2.0.
        scale: factor on the three lengths above (assumed; 0.2 gives a machining-hexapod size).
        d: diameter of each leg's solid circular section (m); assumed, the paper's 50 mm (the demo's
            telescopic legs, a Ø100/Ø60 tube and a Ø60 rod, are ``demo_sections=True``).
        demo_sections: legs as the demo's two steps, the tube over the lower half of the home
            length, the rod above it (MathWorks demo radii), instead of one uniform section.
        E: Young's modulus (Pa); assumed, the paper's steel 210 GPa.
        nu: Poisson's ratio; assumed 0.3.
        actuator_stiffness: axial stiffness of every actuator when locked (N/m), in series with its
            leg (``elastic.actuators``); None (default) keeps the actuators rigid.
    """

    base_radius: float = 3.0
    top_radius: float = 1.0
    base_half_angle: float = math.radians(2.5)
    top_half_angle: float = math.radians(10.0)
    home_height: float = 2.0
    scale: float = 1.0
    d: float = 0.05
    demo_sections: bool = False
    E: float = 210.0e9
    nu: float = 0.3
    actuator_stiffness: float | None = None

    def __post_init__(self) -> None:
        check_optional_positive(self, "actuator_stiffness")
        check_params(self, positive=("base_radius", "top_radius", "home_height", "scale", "d", "E"),
                     finite=("base_half_angle", "top_half_angle", "nu"))


def joint_points(params: Params = Params()) -> tuple[np.ndarray, np.ndarray]:
    """(6, 3) base joint centres (base frame) and (6, 3) S centres (platform frame), m."""
    k = np.arange(6)
    side = np.where(k % 2 == 0, -1.0, 1.0)
    base_angle = 2 * np.pi / 3 * (k // 2) + side * params.base_half_angle
    top_angle = 2 * np.pi / 3 * (k // 2) + np.pi / 3 - side * params.top_half_angle
    # Base pair i sits at 120°·i; each of its legs goes to the nearer joint of a top pair.
    top_angle = np.where(side < 0, top_angle - 2 * np.pi / 3, top_angle)
    rb, rt = params.scale * params.base_radius, params.scale * params.top_radius
    circle = lambda r, a: np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)], -1)
    return circle(rb, base_angle), circle(rt, top_angle)


def home_task(params: Params = Params()) -> dict[str, float]:
    """Task coordinates of the home pose: platform centred, parallel to the base (m, rad)."""
    return {"x": 0.0, "y": 0.0, "z": params.scale * params.home_height, "rx": 0.0, "ry": 0.0, "rz": 0.0}


def inverse_kinematics(params: Params, pose) -> np.ndarray:
    """Leg lengths |b_i s_i| for task coordinates x, y, z (m), rx, ry, rz (rad), R = Rx·Ry·Rz.

    Args:
        pose: mapping of the six task coordinates, numbers or broadcastable arrays ``(...)``.

    Returns:
        ``(..., 6)`` actuator values (m), in ``name_mot`` order.

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
    """
    x, y, z, a, b, c = task_arrays(pose, TASK)
    R = rx(a) @ ry(b) @ rz(c)
    base, top = joint_points(params)
    s = np.stack([x, y, z], -1)[..., None, :] + np.einsum("...ij,kj->...ki", R, top)
    return np.linalg.norm(s - base, axis=-1)


def generate(params: Params = Params()) -> tuple[str, str]:
    """URDF and YAML sidecar texts (deterministic) of the 6-UPS ``params``."""
    base, top = joint_points(params)
    home = home_task(params)
    o = np.array([home["x"], home["y"], home["z"]])
    R0 = rotation_xyz(home["rx"], home["ry"], home["rz"])
    s = o + top @ R0.T
    r = 0.5 * params.d
    tree = Tree("gough_stewart_6ups", "6-UPS Gough-Stewart platform, SI units, written by pmstiff.machines."
                "gough_stewart; loops closed by its YAML sidecar")
    tree.base_visuals([Tree.cylinder(1.1 * params.scale * params.base_radius, 0.02 * params.scale,
                                     (0.0, 0.0, -0.01 * params.scale), material="base")])
    frames = []
    for i in range(6):
        leg = f"leg{i + 1}"
        tangent = np.cross([0.0, 0.0, 1.0], base[i])
        frames.append(u_p_leg(tree, leg, base[i], s[i], tangent, r))
    last = spherical(tree, "leg1", "leg1_upper", frames[0], s[0])
    plate = Tree.cylinder(1.1 * params.scale * params.top_radius, 0.03 * params.scale, material="platform")
    tree.fixed("platform_joint", last, "platform", R0, o, visuals=[plate])
    for i in range(1, 6):
        tree.fixed(f"platform_s{i + 1}_joint", "platform", f"platform_s{i + 1}", R0, s[i])
    elastic = {"materials": {"steel": material(params.E, params.nu)}, "sections": _sections(params),
               "members": [_member(params, i + 1, float(np.linalg.norm(s[i] - base[i]))) for i in range(6)],
               **actuator_springs(ACTUATORS, params.actuator_stiffness)}
    yaml_text = sidecar(
        "6-UPS Gough-Stewart platform (pmstiff gallery '6-ups'), SI units (m, rad, Pa).\n"
        "Geometry: MathWorks Simscape Multibody Stewart platform demo; sections and material assumed.",
        "6-UPS Gough-Stewart platform", f"{NAME}.urdf",
        [(f"leg{i}_tip", f"platform_s{i}") for i in range(2, 7)], ["3d"] * 5, ACTUATORS, "platform",
        {"coordinates": list(TASK), "rotation_order": "xyz"}, tree.home, elastic)
    return tree.text(), yaml_text


def _sections(params: Params) -> dict:
    if not params.demo_sections:
        return {"rod": solid(params.d)}
    # MathWorks demo: lower leg a tube of outer radius 0.05 m, inner 0.03 m; upper leg solid 0.03 m.
    return {"tube": {"shape": "hollow_circle", "d": 0.1 * params.scale, "d_inner": 0.06 * params.scale},
            "rod": solid(0.06 * params.scale)}


def _member(params: Params, i: int, home_length: float) -> dict:
    member = {"name": f"leg{i}", "from": f"leg{i}_lower", "to": f"leg{i}_tip"}
    if params.demo_sections:
        member["segments"] = [{"length": 0.5 * home_length, "section": "tube"}, {"section": "rod"}]
    else:
        member["section"] = "rod"
    member["material"] = "steel"
    return member


__all__ = ["NAME", "TASK", "ACTUATORS", "Params", "joint_points", "home_task", "inverse_kinematics",
           "generate"]
