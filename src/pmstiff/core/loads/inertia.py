"""The mass model of a described mechanism (docs/format.md 3.7): bodies, members, payload.

Three kinds of mass, each attached to a frame whose twist (at its origin, base axes) the
stiffness model already knows, including the virtual joints' share:

- every URDF link's ``<inertial>``: Pinocchio merges a link hung by fixed joints into its joint's
  body (``model.inertias``) and keeps the hung link's own inertia on the fixed joint's frame, so
  each link is a rigid inertia on its own frame (a member's deflection then moves exactly the
  links it carries);
- a member with a material ``density``: a straight bar of mass ρ·ΣA·L whose velocity is
  interpolated linearly between its two end frames (the rod's consistent mass,
  [[m/3, m/6], [m/6, m/3]] per axis on the end velocities). This is exact for the bar's rigid
  motion (apart from the spin about its own axis and the rotary inertia of its section, both of
  order (d/L)²) and for its axial stretch. For bending it puts 1/3 of the bar's mass at the
  tip where the cubic shape of a cantilever gives 33/140: the frequency of a tip mass M on the
  bar is then low by about 0.05·m/M (0.5 % when the bar weighs 10 % of M). The bar's own
  bending modes are not represented here: :mod:`pmstiff.core.modes.member_modes` (springs in a row
  carrying the member's mass, the default above 2 % of the moving mass) and
  :func:`pmstiff.fea.modes` have them;
- the ``payload``: a rigid inertia on its frame.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ...errors import InputError, PmStiffError
from ..spatial.screws import skew


def spatial_inertia(mass: float, com: np.ndarray, I_com: np.ndarray) -> np.ndarray:
    """``(6, 6)`` spatial inertia at a point, linear first (kg, kg·m, kg·m²).

    ``com`` ``(3,)``: the centre of mass relative to that point (m); ``I_com`` ``(3, 3)`` about the
    COM (kg·m²); both in the axes the result is written in. M = [[m·1, −m·[c]×], [m·[c]×,
    I_c − m·[c]×²]].
    """
    c = skew(np.asarray(com, float))
    out = np.zeros((6, 6))
    out[:3, :3] = mass * np.eye(3)
    out[:3, 3:] = -mass * c
    out[3:, :3] = mass * c
    out[3:, 3:] = np.asarray(I_com, float) - mass * c @ c
    return out


def link_inertias(model: pin.Model) -> list[tuple[int, str, pin.Inertia]]:
    """``[(frame id, link name, inertia in that frame)]`` of every moving link with a mass.

    The joint's own link sits on the joint's frame; a link hung by fixed joints on the fixed
    joint's frame (where Pinocchio's URDF parser keeps it). Links on the base do not move.
    """
    out = []
    for j in range(1, model.njoints):
        own = model.inertias[j].toDynamicParameters()
        joint_frame = None
        for k, f in enumerate(model.frames):
            if int(f.parentJoint) != j:
                continue
            if f.type == pin.FrameType.JOINT and joint_frame is None:
                joint_frame = k
            elif f.type == pin.FrameType.FIXED_JOINT and f.inertia.mass > 0:
                own = own - f.placement.act(f.inertia).toDynamicParameters()
                out.append((k, _child_link(model, k), f.inertia))
        I = pin.Inertia.FromDynamicParameters(own)
        if joint_frame is not None and I.mass > 1e-12 * max(model.inertias[j].mass, 1e-300):
            out.append((joint_frame, _child_link(model, joint_frame), I))
    return out


def _child_link(model: pin.Model, frame: int) -> str:
    for f in model.frames:
        if f.type == pin.FrameType.BODY and int(f.parentFrame) == frame:
            return f.name
    return model.frames[frame].name


def member_length(segments, L: float, name: str) -> list[tuple[float, float, float]]:
    """``[(s0, s1, A)]`` of a member's segments over ``[0, L]`` (m, m²).

    Raises:
        InputError: the segments are longer than the member.
    """
    out, s = [], 0.0
    for length, sec in segments:
        end = L if length is None else s + length
        if end > L * (1 + 1e-9):
            raise InputError(f"member {name!r}: segments {end:.6g} m long on a member of length {L:.6g} m; "
                             "expected segment lengths that add up to less than the member's length")
        out.append((s, end, sec.A))
        s = end
    return out


def bar_coefficients(pieces, rho: float, L: float) -> tuple[float, float, float]:
    """(c_aa, c_ab, c_bb) (kg): ∫ρA·(1−u)², ∫ρA·u(1−u), ∫ρA·u² over the bar (u = s/L).

    The kinetic energy of the bar is ½·(c_aa·|v_a|² + 2·c_ab·v_a·v_b + c_bb·|v_b|²) for end
    velocities v_a, v_b; c_aa + 2·c_ab + c_bb is its mass.
    """
    caa = cab = cbb = 0.0
    for s0, s1, A in pieces:
        u0, u1 = s0 / L, s1 / L
        w = rho * A * L
        caa += w * ((1 - u0) ** 3 - (1 - u1) ** 3) / 3
        cbb += w * (u1 ** 3 - u0 ** 3) / 3
        cab += w * ((u1 ** 2 - u0 ** 2) / 2 - (u1 ** 3 - u0 ** 3) / 3)
    return caa, cab, cbb


def member_mass(mech, member, q) -> float:
    """A member's own mass at ``q`` (kg): density × section area × length, stepped members by segment."""
    rho = member.material.density
    if rho is None:
        return 0.0
    L = float(np.linalg.norm(mech.placement(q, member.to_frame).translation
                             - mech.placement(q, member.from_frame).translation))
    return sum(rho * A * (s1 - s0) for s0, s1, A in member_length(member.segments, L, member.name))


def payload_inertia(payload) -> pin.Inertia:
    """The payload's inertia in its frame (Pinocchio's ``Inertia``: mass, COM, inertia about the COM)."""
    return pin.Inertia(payload.mass, np.array(payload.com), np.array(payload.inertia))


def mass_summary(mech) -> str:
    """The moving mass split by part (bodies, members, payload) for ``pmstiff check``."""
    bodies = sum(I.mass for _, _, I in link_inertias(mech.model))
    lines = ["  moving mass (docs/format.md 3.7):", f"    bodies (URDF <inertial>): {bodies:.6g} kg"]
    dense = [m for m in mech.members if m.material.density is not None]
    if dense:
        try:
            q = mech.home
            mass = sum(member_mass(mech, m, q) for m in dense)
            lines.append(f"    members (density, {len(dense)} of {len(mech.members)}): {mass:.6g} kg at home")
        except PmStiffError as exc:
            mass = 0.0
            lines.append(f"    members: not evaluated ({exc})")
    else:
        mass = 0.0
        lines.append("    members: none with a density")
    p = mech.description.payload
    pay = 0.0 if p is None else p.mass
    lines.append(f"    payload: {pay:.6g} kg" + ("" if p is None else f" on {p.frame or mech.platform_frame}"))
    lines.append(f"    total: {bodies + mass + pay:.6g} kg")
    return "\n".join(lines) + "\n"
