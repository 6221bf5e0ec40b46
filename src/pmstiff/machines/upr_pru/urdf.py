"""URDF generator for the 2UPR–2PRU manipulator: a tree of four open chains.

URDF has no loops, so the mechanism is written as four serial chains from
``base_link`` (limb order upr1, upr2, pru3, pru4, joints in the order of
:data:`pmstiff.machines.upr_pru.kinematics.JOINTS`) plus a YAML sidecar that closes them: each
chain ends in a ``<limb>_tip`` frame at the platform centre o with the platform
orientation, and the sidecar welds ``platform`` (on chain upr1) to the three other
tips with 6D closures (the convention of Gepetto's example-parallel-robots).

Frames of every flexible link (one beam per limb, from B_i to A_i) are links of
the tree: ``<limb>_B`` at the base-side joint point B_i, ``<limb>_A`` at the
platform-side point A_i. The sidecar names them, with section and material.

Text output is deterministic (floats written with ``repr``), so the checked-in
files can be compared byte for byte with a regenerated copy.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ...errors import DesignError, InputError
from .._description import STEEL_DENSITY, micron, number, numbers, plate_inertial, yaml_number
from .design import Design, as_design
from .kinematics import JOINTS, LIMBS, assemble

URDF_NAME = "2upr2pru.urdf"
CLOSURES_NAME = "2upr2pru.closures.yaml"
ROBOT_NAME = "2upr2pru"

# Pinocchio's URDF parser (through urdfdom) visits the children of a link in the
# alphabetical order of their joint names, not in file order. These fixed mount
# joints sort as limb 1..4, so the movable joints come out in limb order.
_MOUNT_JOINT = {"upr1": "mount1_upr1", "upr2": "mount2_upr2",
                "pru3": "mount3_pru3", "pru4": "mount4_pru4"}
_GRID = (13, 17, 17)                        # z, beta, gamma samples for joint limits
_PAD_RELATIVE, _PAD_ABSOLUTE = 0.10, 1e-3   # limit margin: 10 % of range + 1 mm | mrad

_MATERIALS = {"steel": "0.70 0.72 0.75 1", "piston": "0.90 0.90 0.92 1",
              "joint": "0.85 0.33 0.10 1", "rail": "0.30 0.30 0.32 1",
              "platform": "0.20 0.45 0.80 1"}


def generate(design: Design) -> tuple[str, str]:
    """The URDF text and the closures YAML text of ``design``.

    Returns:
        (urdf_text, closures_yaml_text), both deterministic for a given design.

    Raises:
        DesignError: no pose of the design's ranges can be assembled.
    """
    design = as_design(design)
    limits = joint_limits(design)
    return _urdf_text(design, limits), _closures_text(design)


def write(design: Design, out_dir: str | Path) -> tuple[Path, Path]:
    """Write ``2upr2pru.urdf`` and ``2upr2pru.closures.yaml`` into ``out_dir``.

    The directory is created if needed; existing files are overwritten. Both texts are
    generated before anything is written.

    Returns:
        (urdf_path, closures_path).

    Raises:
        DesignError: as :func:`generate`.
        InputError: the folder cannot be created or a file cannot be written.
    """
    urdf_text, closures_text = generate(design)
    out_dir = Path(out_dir)
    urdf_path, closures_path = out_dir / URDF_NAME, out_dir / CLOSURES_NAME
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        urdf_path.write_text(urdf_text, encoding="utf-8", newline="\n")
        closures_path.write_text(closures_text, encoding="utf-8", newline="\n")
    except OSError as exc:
        raise InputError(f"cannot write the URDF into {str(out_dir)!r}: {exc.strerror or exc}") from None
    return urdf_path, closures_path


def joint_names() -> list[str]:
    """The 16 movable joint names, limb by limb in URDF (and Pinocchio) order."""
    return [f"{limb}_{joint}" for limb in LIMBS for joint in JOINTS[limb]]


def joint_limits(design: Design) -> dict[str, tuple[float, float]]:
    """Joint ranges (rad | m) that hold every reachable pose of the design's ranges.

    A grid over z ∈ ``z_range``, β ∈ ±``beta_limit``, γ ∈ ±``gamma_limit`` is
    assembled in closed form, plus the edge of reach found by bisection along each
    β line (there a PRU link is horizontal and its angles are steepest, so a grid
    alone misses the extremes). Each joint's extremes are padded by 10 % of the
    range plus 1 mm (or 1 mrad) and rounded outwards to 1e-4, so the text does not
    depend on the last bits of the trigonometry.

    Returns:
        ``{joint name: (lower, upper)}`` for the 16 movable joints.

    Raises:
        DesignError: no pose of the design's ranges can be assembled.
    """
    design = as_design(design)
    z = np.linspace(*design.z_range, _GRID[0])
    beta = np.linspace(-design.beta_limit, design.beta_limit, _GRID[1])
    gamma = np.linspace(-design.gamma_limit, design.gamma_limit, _GRID[2])
    zz, bb, gg = np.meshgrid(z, beta, gamma, indexing="ij")
    asm = assemble(design, zz, bb, gg, on_unreachable="nan")
    if not asm.reachable.any():
        raise DesignError(f"design {design.name!r}: no reachable pose in z_range = {design.z_range} m, "
                          f"|beta| <= {design.beta_limit:.6g} rad, |gamma| <= {design.gamma_limit:.6g} rad; "
                          "expected limbs that reach (PRU links l at least their horizontal span, "
                          "UPR strokes at least the link diameter d)")
    values = [asm.joints[asm.reachable]]                                  # (N, 4, 4)
    ok = asm.reachable
    edge = ok[:, 1:, :] != ok[:, :-1, :]                                  # reach changes along β
    if edge.any():
        i, j, k = np.nonzero(edge)
        inside = np.where(ok[i, j, k], bb[i, j, k], bb[i, j + 1, k])
        outside = np.where(ok[i, j, k], bb[i, j + 1, k], bb[i, j, k])
        for _ in range(60):
            mid = (inside + outside) / 2
            reach = assemble(design, zz[i, j, k], mid, gg[i, j, k], on_unreachable="nan").reachable
            inside, outside = np.where(reach, mid, inside), np.where(reach, outside, mid)
        values.append(assemble(design, zz[i, j, k], inside, gg[i, j, k]).joints)
    values = np.concatenate(values)
    lo, hi = values.min(axis=0), values.max(axis=0)
    pad = _PAD_RELATIVE * (hi - lo) + _PAD_ABSOLUTE
    out = {}
    for k, limb in enumerate(LIMBS):
        for j, joint in enumerate(JOINTS[limb]):
            out[f"{limb}_{joint}"] = (math.floor((lo[k, j] - pad[k, j]) * 1e4) / 1e4,
                                      math.ceil((hi[k, j] + pad[k, j]) * 1e4) / 1e4)
    return out


# -- URDF ---------------------------------------------------------------------------
def _origin(xyz=(0.0, 0.0, 0.0)) -> str:
    return f'<origin xyz="{numbers(xyz)}" rpy="0.0 0.0 0.0"/>'


def _visual(name: str, geometry: str, material: str, xyz=(0.0, 0.0, 0.0)) -> str:
    return (f'    <visual name="{name}">\n      {_origin([micron(c) for c in xyz])}\n'
            f'      <geometry>{geometry}</geometry>\n      <material name="{material}"/>\n'
            f'    </visual>\n')


def _cylinder(radius: float, length: float) -> str:
    return f'<cylinder radius="{number(micron(radius))}" length="{number(micron(length))}"/>'


def _sphere(radius: float) -> str:
    return f'<sphere radius="{number(micron(radius))}"/>'


def _box(*size: float) -> str:
    return f'<box size="{numbers(micron(c) for c in size)}"/>'


def _link(name: str, visuals: str = "", inertial: str = "") -> str:
    return f'  <link name="{name}">\n{inertial}{visuals}  </link>\n'


def _joint(name: str, kind: str, parent: str, child: str, xyz=(0.0, 0.0, 0.0),
           axis=None, limit=None) -> str:
    text = (f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n    {_origin(xyz)}\n')
    if axis is not None:
        text += f'    <axis xyz="{numbers(axis)}"/>\n'
    if limit is not None:
        text += (f'    <limit lower="{number(limit[0])}" upper="{number(limit[1])}" '
                 f'effort="10000.0" velocity="1.0"/>\n')
    return text + "  </joint>\n"


_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


def _upr_chain(design: Design, limb: str, sign: float, limits: dict) -> str:
    """UPR limb: U at B = (0, sign·l2, 0), P along the link, R about u at A."""
    d = design.d
    stroke_min = limits[f"{limb}_p"][0]
    sleeve = 0.9 * max(stroke_min, 2 * d)             # outer cylinder from B and piston from A
    parts = [
        _link(f"{limb}_mount"),
        _joint(_MOUNT_JOINT[limb], "fixed", "base_link", f"{limb}_mount"),
        _joint(f"{limb}_u1", "revolute", f"{limb}_mount", f"{limb}_yoke",
               (0.0, sign * design.l2, 0.0), _Y, limits[f"{limb}_u1"]),
        _link(f"{limb}_yoke", _visual(f"{limb}_u_ball", _sphere(0.8 * d), "joint")),
        _joint(f"{limb}_u2", "revolute", f"{limb}_yoke", f"{limb}_B", axis=_X,
               limit=limits[f"{limb}_u2"]),
        _link(f"{limb}_B", _visual(f"{limb}_cylinder", _cylinder(0.8 * d, sleeve), "steel",
                                   (0.0, 0.0, sleeve / 2))),
        _joint(f"{limb}_p", "prismatic", f"{limb}_B", f"{limb}_piston", axis=_Z,
               limit=limits[f"{limb}_p"]),
        _link(f"{limb}_piston", _visual(f"{limb}_rod", _cylinder(0.5 * d, sleeve), "piston",
                                        (0.0, 0.0, -sleeve / 2))),
        _joint(f"{limb}_r", "revolute", f"{limb}_piston", f"{limb}_A", axis=_X,
               limit=limits[f"{limb}_r"]),
        _link(f"{limb}_A", _visual(f"{limb}_r_ball", _sphere(0.7 * d), "joint")),
        _joint(f"{limb}_tip_joint", "fixed", f"{limb}_A", f"{limb}_tip",
               (0.0, -sign * design.l1, 0.0)),
        _link(f"{limb}_tip"),
    ]
    return "".join(parts)


def _pru_chain(design: Design, limb: str, sign: float, limits: dict) -> str:
    """PRU limb: slider along z at x = sign·l4, R about y at B, U at A (y, then u)."""
    d, (q_lo, q_hi) = design.d, limits[f"{limb}_p"]
    rail = (sign * design.l4, 0.0, (q_lo + q_hi) / 2)
    parts = [
        _link(f"{limb}_mount", _visual(f"{limb}_rail", _box(0.5 * d, 0.5 * d, q_hi - q_lo + 2 * d),
                                       "rail", rail)),
        _joint(_MOUNT_JOINT[limb], "fixed", "base_link", f"{limb}_mount"),
        _joint(f"{limb}_p", "prismatic", f"{limb}_mount", f"{limb}_slider",
               (sign * design.l4, 0.0, 0.0), _Z, (q_lo, q_hi)),
        _link(f"{limb}_slider", _visual(f"{limb}_carriage", _box(1.5 * d, 1.5 * d, 2 * d), "joint")),
        _joint(f"{limb}_r", "revolute", f"{limb}_slider", f"{limb}_B", axis=_Y,
               limit=limits[f"{limb}_r"]),
        _link(f"{limb}_B", _visual(f"{limb}_link", _cylinder(0.5 * d, design.l), "steel",
                                   (0.0, 0.0, design.l / 2))),
        _joint(f"{limb}_u1", "revolute", f"{limb}_B", f"{limb}_A", (0.0, 0.0, design.l), _Y,
               limits[f"{limb}_u1"]),
        _link(f"{limb}_A", _visual(f"{limb}_u_ball", _sphere(0.7 * d), "joint")),
        _joint(f"{limb}_u2", "revolute", f"{limb}_A", f"{limb}_yoke", axis=_X,
               limit=limits[f"{limb}_u2"]),
        _link(f"{limb}_yoke"),
        _joint(f"{limb}_tip_joint", "fixed", f"{limb}_yoke", f"{limb}_tip",
               (-sign * design.l3, 0.0, 0.0)),
        _link(f"{limb}_tip"),
    ]
    return "".join(parts)


def _urdf_text(design: Design, limits: dict) -> str:
    d = design.d
    head = (f'<?xml version="1.0"?>\n<!-- 2UPR-2PRU parallel manipulator as a tree of four chains, '
            f'SI units. Generated by pmstiff.urdf from design {_comment_safe(design.name)} '
            f'(digest {design.digest()}); loops closed by {CLOSURES_NAME}. -->\n'
            f'<robot name="{ROBOT_NAME}">\n')
    materials = "".join(f'  <material name="{name}"><color rgba="{rgba}"/></material>\n'
                        for name, rgba in _MATERIALS.items())
    base_visuals = "".join(_visual(f"base_pivot{k}", _box(2 * d, 2 * d, d), "rail", (0.0, s * design.l2, -d))
                           for k, s in ((1, -1.0), (2, 1.0)))
    body = [_link("base_link", base_visuals),
            _upr_chain(design, "upr1", -1.0, limits), _upr_chain(design, "upr2", 1.0, limits),
            _pru_chain(design, "pru3", -1.0, limits), _pru_chain(design, "pru4", 1.0, limits),
            _joint("platform_joint", "fixed", "upr1_tip", "platform"),
            _link("platform", _visual("platform_plate", _box(2 * design.l3, 2 * design.l1, 0.5 * d), "platform"),
                  plate_inertial([(_box(2 * design.l3, 2 * design.l1, 0.5 * d), "platform", (0.0, 0.0, 0.0), None)]))]
    return head + materials + "".join(body) + "</robot>\n"


def _comment_safe(text: str) -> str:
    """Text that can sit inside an XML comment ("--" may not)."""
    return json.dumps(text)[1:-1].replace("--", "- -")


# -- closures YAML -------------------------------------------------------------------
def _closures_text(design: Design) -> str:
    others = ("upr2_tip", "pru3_tip", "pru4_tip")
    lines = [f"# Loop closures of {URDF_NAME} (convention of Gepetto's example-parallel-robots),",
             "# with pmstiff additions: flexible links and the design, SI units (m, Pa, rad).",
             f"name: {ROBOT_NAME}",
             f"urdf: {URDF_NAME}",
             "closed_loop: [" + ", ".join(f"[platform, {t}]" for t in others) + "]",
             "type: [6D, 6D, 6D]",
             "actuated: [" + ", ".join(f"{limb}_p" for limb in LIMBS) + "]",
             "platform: platform",
             "# paper Eq. 1: R = Ry(beta)·Rx(gamma), p = (z·tan(beta), 0, z)",
             "task: {coordinates: [z, ry, rx], rotation_order: yxz}",
             "flexible_links:"]
    section = f"{{shape: solid_circle, d: {yaml_number(design.d)}, shear_coefficient: {yaml_number(design.k_shear)}}}"
    material = f"{{E: {yaml_number(design.E)}, G: {yaml_number(design.G)}, nu: {yaml_number(design.nu)}, density: {yaml_number(STEEL_DENSITY)}}}"
    for limb in LIMBS:
        joints = ", ".join(f"{limb}_{j}" for j in JOINTS[limb])
        lines += [f"  {limb}:", f"    from: {limb}_B", f"    to: {limb}_A", f"    tip: {limb}_tip",
                  f"    joints: [{joints}]", f"    section: {section}", f"    material: {material}"]
    lines.append("design:")
    for key, value in design.to_dict().items():
        if isinstance(value, str):
            text = json.dumps(value)                    # a JSON string is a YAML double-quoted scalar
        elif isinstance(value, list):
            text = "[" + ", ".join(yaml_number(v) for v in value) + "]"
        else:
            text = yaml_number(value)
        lines.append(f"  {key}: {text}")
    return "\n".join(lines) + "\n"
