"""Tricept-like manipulator: three UPS legs (actuated) and a central passive UP limb (a U joint at the
base centre and a passive prismatic joint, the platform fixed to its end); 3 DoF, the tool point's
x, y, z.

No numeric source was found for the Tricept (Neos Robotics, after K.-E. Neumann's patent SE8502327):
every length here is an assumption, chosen for a machine of about 1 m reach.

The description: the central limb carries the platform (U as two revolutes, P passive, platform
fixed to the slide); each UPS leg ends in a frame at its S centre joined to the platform by a ``3d``
closure. The legs and the central tube are flexible members (U centre to S centre, U centre to the
platform centre); the central member spans the passive slide, so it carries no axial force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import UnreachablePoseError
from ._description import Tree, X, Y, Z, check_params, material, sidecar, solid
from ._legs import leg_lengths, rx, ry, task_arrays, three_legs, u_p_leg

NAME = "tricept"
TASK = ("x", "y", "z")
ACTUATORS = ("leg1_p", "leg2_p", "leg3_p")


@dataclass(frozen=True)
class Params:
    """Geometry and elastic data of a Tricept-like machine (SI units; all geometry assumed).

    Attributes:
        base_radius: radius of the legs' U joint circle (m); assumed 0.5.
        platform_radius: radius of the legs' S joint circle (m); assumed 0.2.
        home_length: central limb, base U centre to platform centre, at home (m); assumed 1.0.
        tool_offset: tool point beyond the platform centre along the central axis (m); assumed 0.3.
        d: diameter of each leg's solid circular section (m); assumed, the paper's 50 mm.
        d_central: diameter of the central tube's solid section (m); assumed, the paper's 50 mm.
        E: Young's modulus (Pa); assumed, the paper's steel 210 GPa.
        nu: Poisson's ratio; assumed 0.3.
    """

    base_radius: float = 0.5
    platform_radius: float = 0.2
    home_length: float = 1.0
    tool_offset: float = 0.3
    d: float = 0.05
    d_central: float = 0.05
    E: float = 210.0e9
    nu: float = 0.3

    def __post_init__(self) -> None:
        check_params(self, positive=("base_radius", "platform_radius", "home_length", "d", "d_central", "E"),
                     finite=("tool_offset", "nu"))


def home_task(params: Params = Params()) -> dict[str, float]:
    """Tool point at home: the central limb vertical (m)."""
    return {"x": 0.0, "y": 0.0, "z": params.home_length + params.tool_offset}


def joint_points(params: Params = Params()) -> tuple[np.ndarray, np.ndarray]:
    """(3, 3) leg U centres (base frame) and (3, 3) S centres (platform frame), at 90° + 120°·i, m."""
    return three_legs(params.base_radius, params.platform_radius, np.pi / 2)


def platform_pose(params: Params, pose) -> tuple[np.ndarray, np.ndarray]:
    """Platform orientation ``(..., 3, 3)`` and centre ``(..., 3)`` (m) for the tool point x, y, z.

    The central U turns about base x by θ1, then about the moved y by θ2: the axis is
    d = Rx(θ1)·Ry(θ2)·e_z = (sin θ2, −sin θ1·cos θ2, cos θ1·cos θ2), the tool point is
    (q + tool_offset)·d, so θ2 = asin(d_x), θ1 = atan2(−d_y, d_z), R = Rx(θ1)·Ry(θ2).

    Raises:
        InputError: a coordinate is missing, unknown or not finite.
        UnreachablePoseError: the tool point is nearer the base centre than the tool offset allows.
    """
    x, y, z = task_arrays(pose, TASK)
    t = np.stack([x, y, z], -1)
    reach = np.linalg.norm(t, axis=-1)
    length = reach - params.tool_offset
    if (length <= 0).any() or (z <= 0).any():
        raise UnreachablePoseError(f"tricept central limb: tool point {dict(pose)!r} needs a central length "
                                   f"{np.min(length)!r} m; expected > 0 and z > 0")
    d = t / reach[..., None]
    R = rx(np.arctan2(-d[..., 1], d[..., 2])) @ ry(np.arcsin(d[..., 0]))
    return R, length[..., None] * d


def inverse_kinematics(params: Params, pose) -> np.ndarray:
    """Leg lengths |b_i s_i| (m), ``(..., 3)`` in ``name_mot`` order, for the tool point x, y, z (m).

    Raises:
        InputError, UnreachablePoseError: as :func:`platform_pose`.
    """
    R, o = platform_pose(params, pose)
    return leg_lengths(R, o, *joint_points(params))


def generate(params: Params = Params()) -> tuple[str, str]:
    """URDF and YAML sidecar texts (deterministic) of the Tricept-like ``params``."""
    base, top = joint_points(params)
    R0, o = platform_pose(params, home_task(params))
    s = o + top @ R0.T
    r, rc, L = 0.5 * params.d, 0.5 * params.d_central, params.home_length
    tree = Tree("tricept", "Tricept-like manipulator (3 UPS + central UP), SI units, written by "
                "pmstiff.machines.tricept; loops closed by its YAML sidecar")
    tree.base_visuals([Tree.cylinder(1.2 * params.base_radius, 0.02, (0.0, 0.0, -0.04), material="base")])
    tree.joint("centre_u1", "revolute", "base", "centre_cross", np.eye(3), np.zeros(3), axis=X,
               visuals=[Tree.sphere(1.5 * rc)])
    tree.joint("centre_u2", "revolute", "centre_cross", "centre_lower", np.eye(3), np.zeros(3), axis=Y,
               visuals=[Tree.cylinder(1.3 * rc, 0.6 * L, (0.0, 0.0, 0.3 * L))])
    tree.joint("centre_p", "prismatic", "centre_lower", "centre_upper", np.eye(3), np.zeros(3), axis=Z,
               home=L, limit=(0.4 * L, 1.8 * L),
               visuals=[Tree.cylinder(rc, 0.8 * L, (0.0, 0.0, -0.4 * L), material="piston")])
    tree.fixed("platform_joint", "centre_upper", "platform", R0, o,
               visuals=[Tree.cylinder(1.2 * params.platform_radius, 0.03, material="platform")])
    tool = o + R0 @ [0.0, 0.0, params.tool_offset]
    spindle = ([Tree.rod((0.0, 0.0, -params.tool_offset), (0.0, 0.0, 0.0), 0.6 * rc, material="piston")]
               if params.tool_offset != 0 else [])
    tree.fixed("tool_joint", "platform", "tool", R0, tool, visuals=spindle)
    for i in range(3):
        tree.fixed(f"platform_s{i + 1}_joint", "platform", f"platform_s{i + 1}", R0, s[i])
    for i in range(3):
        u_p_leg(tree, f"leg{i + 1}", base[i], s[i], np.cross([0.0, 0.0, 1.0], base[i]), r)
    members = [{"name": f"leg{i}", "from": f"leg{i}_lower", "to": f"leg{i}_tip", "section": "rod",
                "material": "steel"} for i in (1, 2, 3)]
    members.append({"name": "centre", "from": "centre_lower", "to": "platform", "section": "tube",
                    "material": "steel"})
    elastic = {"materials": {"steel": material(params.E, params.nu)},
               "sections": {"rod": solid(params.d), "tube": solid(params.d_central)}, "members": members}
    yaml_text = sidecar(
        "Tricept-like manipulator, 3 UPS legs + central passive UP limb (pmstiff gallery 'tricept'),\n"
        "SI units (m, rad, Pa). No public geometry: every length, section and material is assumed.",
        "Tricept-like (3-UPS + UP)", f"{NAME}.urdf", [(f"leg{i}_tip", f"platform_s{i}") for i in (1, 2, 3)], ["3d"] * 3,
        ACTUATORS, "platform", {"frame": "tool", "coordinates": list(TASK), "rotation_order": "xyz"},
        tree.home, elastic)
    return tree.text(), yaml_text


__all__ = ["NAME", "TASK", "ACTUATORS", "Params", "home_task", "joint_points", "platform_pose",
           "inverse_kinematics", "generate"]
