"""3-PRS parallel manipulator with vertical rails, a Sprint Z3-like head: three sliders on fixed
vertical rails at 120° (actuated), each carrying a revolute joint (axis tangent to the base circle),
a link of fixed length and a spherical joint on the platform; 3 DoF (z and two tilts; x, y, rz
are parasitic motions).

Default geometry: Nigatu & Kim, Appl. Sci. 11(10):4690 (2021): moving plate radius 250 mm, fixed
plate (rail) radius 350 mm, leg 657.6473 mm (= √(650² + 100²): sliders at height 0 at the home
height 650 mm), tilts ±40°. There are no public numbers for the DS Technologie Sprint Z3 itself.

The description: leg 1 carries the platform through three revolutes at its S centre; legs 2 and 3
end in a frame at their S centre, joined to the platform by ``3d`` closures. Each link is one
flexible member from the R centre to the S centre; the rails are rigid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import DesignError, UnreachablePoseError
from ._description import Tree, X, Z, check_params, frame_z, material, sidecar, solid
from ._legs import radial_legs_pose, spherical, task_arrays, three_legs

NAME = "3-prs"
TASK = ("z", "rx", "ry")
ACTUATORS = ("leg1_p", "leg2_p", "leg3_p")


@dataclass(frozen=True)
class Params:
    """Geometry and elastic data of a 3-PRS with vertical rails (SI units).

    Attributes:
        base_radius: radius of the rail circle (m); Nigatu & Kim 2021, 0.350.
        platform_radius: radius of the S joint circle (m); Nigatu & Kim 2021, 0.250.
        leg_length: R centre to S centre (m); Nigatu & Kim 2021, 0.6576473.
        home_height: platform height at home, parallel to the base (m); Nigatu & Kim 2021, 0.650.
        tilt_limit: the tilt range ±this of rx and ry (rad); Nigatu & Kim 2021, 40°.
        stroke: rail range (lower, upper) of the slider heights (m); assumed (the source gives none).
        d: diameter of each link's solid circular section (m); assumed, the paper's 50 mm.
        E: Young's modulus (Pa); assumed, the paper's steel 210 GPa.
        nu: Poisson's ratio; assumed 0.3.
    """

    base_radius: float = 0.350
    platform_radius: float = 0.250
    leg_length: float = 0.6576473
    home_height: float = 0.650
    tilt_limit: float = math.radians(40.0)
    stroke: tuple[float, float] = (-0.3, 0.3)
    d: float = 0.05
    E: float = 210.0e9
    nu: float = 0.3

    def __post_init__(self) -> None:
        check_params(self, positive=("base_radius", "platform_radius", "leg_length", "home_height",
                                     "tilt_limit", "d", "E"), finite=("nu",))
        lo, hi = (float(v) for v in self.stroke)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise DesignError(f"Params.stroke = {self.stroke!r}: expected (lower, upper) with lower < upper (m)")
        if self.leg_length <= abs(self.base_radius - self.platform_radius):
            raise DesignError(f"Params.leg_length = {self.leg_length!r} m: expected more than the radius "
                              f"difference {abs(self.base_radius - self.platform_radius)!r} m")


def home_task(params: Params = Params()) -> dict[str, float]:
    """Task coordinates of the home pose (m, rad)."""
    return {"z": params.home_height, "rx": 0.0, "ry": 0.0}


def joint_points(params: Params = Params()) -> tuple[np.ndarray, np.ndarray]:
    """(3, 3) rail feet (base frame, slider height 0) and (3, 3) S centres (platform frame), m."""
    return three_legs(params.base_radius, params.platform_radius)


def platform_pose(params: Params, pose) -> tuple[np.ndarray, np.ndarray]:
    """Platform orientation ``(..., 3, 3)`` and centre ``(..., 3)`` (m) of task coordinates z, rx, ry.

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
    """
    z, a, b = task_arrays(pose, TASK)
    return radial_legs_pose(params.platform_radius, z, a, b)


def inverse_kinematics(params: Params, pose) -> np.ndarray:
    """Slider heights (m), ``(..., 3)`` in ``name_mot`` order, for task z (m), rx, ry (rad).

    Each S centre lies in its leg's radial plane at radius ρ and height h; the slider sits below it,
    q = h − √(l² − (ρ − r_base)²).

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
        UnreachablePoseError: a leg is too short for the pose (names the leg).
    """
    R, o = platform_pose(params, pose)
    base, top = joint_points(params)
    s = o[..., None, :] + np.einsum("...ij,kj->...ki", R, top)
    rho = np.einsum("...ki,ki->...k", s, base / params.base_radius)
    root = params.leg_length**2 - (rho - params.base_radius) ** 2
    if (root < 0).any():
        leg = int(np.argwhere(root < 0)[0][-1]) + 1
        raise UnreachablePoseError(f"3-PRS leg{leg}: pose {dict(pose)!r} needs a link longer than "
                                   f"leg_length = {params.leg_length!r} m")
    return s[..., 2] - np.sqrt(root)


def generate(params: Params = Params()) -> tuple[str, str]:
    """URDF and YAML sidecar texts (deterministic) of the 3-PRS ``params``."""
    base, top = joint_points(params)
    R0, o = platform_pose(params, home_task(params))
    s = o + top @ R0.T
    q = inverse_kinematics(params, home_task(params))
    r, (lo, hi) = 0.5 * params.d, params.stroke
    tree = Tree("prs_3", "3-PRS parallel manipulator on vertical rails, SI units, written by "
                "pmstiff.machines.prs; loops closed by its YAML sidecar")
    rails = [Tree.box((0.6 * params.d, 0.6 * params.d, hi - lo + 0.1), base[i] + [0.0, 0.0, (lo + hi) / 2],
                      material="base") for i in range(3)]
    tree.base_visuals(rails)
    for i in range(3):
        leg = f"leg{i + 1}"
        slider = base[i] + [0.0, 0.0, q[i]]
        tangent = np.cross([0.0, 0.0, 1.0], base[i])
        F = frame_z(s[i] - slider, tangent)
        tree.joint(f"{leg}_p", "prismatic", "base", f"{leg}_slider", np.eye(3), base[i], axis=Z, home=q[i],
                   limit=(lo, hi), visuals=[Tree.box((2.5 * params.d, 2.5 * params.d, 2 * params.d),
                                                     material="joint")])
        tree.joint(f"{leg}_r", "revolute", f"{leg}_slider", f"{leg}_link", F, slider, axis=X,
                   visuals=[Tree.cylinder(r, params.leg_length, (0.0, 0.0, params.leg_length / 2))])
        tree.fixed(f"{leg}_tip_joint", f"{leg}_link", f"{leg}_tip", F, s[i], visuals=[Tree.sphere(1.2 * r)])
        if i == 0:
            last = spherical(tree, leg, f"{leg}_link", F, s[i])
    tree.fixed("platform_joint", last, "platform", R0, o,
               visuals=[Tree.cylinder(1.15 * params.platform_radius, 0.02, material="platform")])
    for i in (1, 2):
        tree.fixed(f"platform_s{i + 1}_joint", "platform", f"platform_s{i + 1}", R0, s[i])
    elastic = {"materials": {"steel": material(params.E, params.nu)}, "sections": {"rod": solid(params.d)},
               "members": [{"name": f"leg{i}", "from": f"leg{i}_link", "to": f"leg{i}_tip",
                            "section": "rod", "material": "steel"} for i in (1, 2, 3)]}
    yaml_text = sidecar(
        "3-PRS on vertical rails, a Sprint Z3-like head (pmstiff gallery '3-prs'), SI units (m, rad, Pa).\n"
        "Geometry: Nigatu & Kim, Appl. Sci. 11(10):4690 (2021); rail stroke, sections and material assumed.",
        "3-PRS (vertical rails)", f"{NAME}.urdf", [("leg2_tip", "platform_s2"), ("leg3_tip", "platform_s3")], ["3d", "3d"],
        ACTUATORS, "platform", {"coordinates": list(TASK), "rotation_order": "xyz"}, tree.home, elastic,
        {"x-tilt_limit": params.tilt_limit})
    return tree.text(), yaml_text


__all__ = ["NAME", "TASK", "ACTUATORS", "Params", "home_task", "joint_points", "platform_pose",
           "inverse_kinematics", "generate"]
