"""Realistic joint and actuator compliances for the 2UPR–2PRU (the paper's future work).

The paper idealises every joint and actuator as rigid. Here each gets catalogue-style
stiffness (assumed values of the right size for this machine, listed in docs/compliance.md):

* actuators: ball-screw drives (:mod:`pmstiff.core.elasticity.actuators`), 32 mm × 10 mm lead, preloaded
  nut, 60° angular-contact thrust support bearings. A UPR leg is an electric cylinder: the
  screw is held at the U end (fixed–free), its nut sits on the piston, ``upr_rod`` short of A,
  so the unsupported length is q − ``upr_rod``. A PRU slider runs on a vertical rail with the
  screw held at both ends (fixed–fixed) over the slider's stroke plus margins.
* R joints: a preloaded pair of angular-contact bearings; U joints: the four needle bearings of
  the cross, written as one revolute bearing pair on each of the U's two revolutes (the yoke
  link between them is the cross, so the engine puts the two in series itself);
  PRU prismatic joints: four linear-guide carriages on two rails (:mod:`pmstiff.core.elasticity.bearings`).
  The UPR's own prismatic joint (piston in cylinder) stays as the paper has it: its
  lateral stiffness is in the leg's beam.

Values SI; :func:`elastic_block` gives the ``elastic: {joints, actuators}`` mapping of
docs/format.md 3.4 at one pose (the actuator stiffness depends on the stroke).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...core.elasticity.actuators import ball_screw_stiffness
from ...core.elasticity.bearings import BearingPair, linear_guide_stiffness, revolute_joint_stiffness
from ...errors import InputError
from .design import Design
from .kinematics import LIMBS
from .urdf import joint_limits

_X, _Y, _Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)


@dataclass(frozen=True)
class Compliances:
    """Assumed catalogue values of the 2UPR–2PRU's drives and joints (SI).

    Attributes:
        screw_d, ball_d, lead: ball screw nominal and ball diameters, lead (m).
        nut: preloaded nut axial stiffness (N/m). support: support bearing set (N/m).
        upr_rod: distance from a UPR leg's nut to A (m): the screw's free length is q − upr_rod.
        min_free_length: shortest free screw length used (m), for retracted legs.
        pru_margin: bearing to end-of-stroke distance on the PRU rails (m).
        revolute: the bearing pair of every R joint.
        cross: one arm pair of a U joint's cross (both arms alike).
        guide_rail_gap, guide_carriage_gap: PRU linear guide: rail spacing and carriage spacing
            along the rail (m). guide_normal, guide_lateral: per carriage (N/m).
    """

    screw_d: float = 0.032
    ball_d: float = 0.00635
    lead: float = 0.010
    nut: float = 7.0e8
    support: float = 7.5e8
    upr_rod: float = 0.25
    min_free_length: float = 0.05
    pru_margin: float = 0.05
    revolute: BearingPair = field(default_factory=lambda: BearingPair(2.5e8, 8.0e7, 0.06))
    cross: BearingPair = field(default_factory=lambda: BearingPair(1.5e8, 2.0e7, 0.07, "single"))
    guide_rail_gap: float = 0.08
    guide_carriage_gap: float = 0.12
    guide_normal: float = 5.0e8
    guide_lateral: float = 3.5e8


def actuator_stiffness(design: Design, q_act, c: Compliances = Compliances(),
                       pru_stroke: tuple[float, float] | None = None) -> np.ndarray:
    """Axial stiffness of the four ball-screw drives at actuator positions ``q_act`` (N/m).

    Args:
        design: the machine (for the PRU stroke when ``pru_stroke`` is not given).
        q_act: ``(..., 4)`` UPR leg lengths q₁, q₂ and PRU slider heights q₃, q₄ (m).
        c: the assumed catalogue values.
        pru_stroke: (lowest, highest) slider height the rail carries (m); default the URDF's
            joint limits of ``pru3_p``.

    Returns:
        ``(..., 4)`` N/m, limb order upr1, upr2, pru3, pru4.

    Raises:
        InputError: ``q_act`` is not ``(..., 4)`` or a slider is outside the rail.
    """
    q = np.asarray(q_act, float)
    if q.shape[-1:] != (4,) or not np.isfinite(q).all():
        raise InputError(f"actuator positions of shape {q.shape}: expected finite (..., 4) (m)")
    if pru_stroke is None:
        pru_stroke = joint_limits(design)["pru3_p"]
    lo, hi = pru_stroke
    span = hi - lo + 2 * c.pru_margin
    common = dict(diameter=c.screw_d, ball_diameter=c.ball_d, nut=c.nut, bearing=c.support,
                  lead=c.lead)
    free = np.maximum(q[..., :2] - c.upr_rod, c.min_free_length)
    upr = ball_screw_stiffness(length=free, **common).axial
    x = q[..., 2:] - lo + c.pru_margin
    if not ((x > 0) & (x < span)).all():
        raise InputError(f"PRU slider heights {q[..., 2:].tolist()} m: expected within the rail "
                         f"[{lo - c.pru_margin:.4g}, {hi + c.pru_margin:.4g}] m")
    pru = ball_screw_stiffness(length=span, mounting="fixed-fixed", position=x, **common).axial
    return np.concatenate([np.broadcast_to(upr, q[..., :2].shape),
                           np.broadcast_to(pru, q[..., 2:].shape)], -1)


def joint_stiffness(c: Compliances = Compliances()) -> dict[str, list]:
    """``{joint: stiffness}`` values of docs/format.md 3.4 for the 2UPR–2PRU's passive joints.

    Joint frames are those of the generated URDF: UPR u1 about y (child: the cross), u2 about
    x, r about x; PRU p along z, r about y, u1 about y (child: the cross), u2 about x.
    """
    cross_y = revolute_joint_stiffness(c.cross, _Y).yaml_value()
    cross_x = revolute_joint_stiffness(c.cross, _X).yaml_value()
    r_x = revolute_joint_stiffness(c.revolute, _X).yaml_value()
    r_y = revolute_joint_stiffness(c.revolute, _Y).yaml_value()
    g, s = c.guide_rail_gap / 2, c.guide_carriage_gap / 2
    carriages = [[0.0, sy * g, sz * s] for sy in (-1, 1) for sz in (-1, 1)]
    guide = linear_guide_stiffness(carriages, axis=_Z, normal=_X, k_normal=c.guide_normal,
                                   k_lateral=c.guide_lateral).yaml_value()
    out = {}
    for limb in LIMBS:
        if limb.startswith("upr"):
            values = {"u1": cross_y, "u2": cross_x, "r": r_x}
        else:
            values = {"p": guide, "r": r_y, "u1": cross_y, "u2": cross_x}
        # Own lists per joint: a YAML dump then writes no anchors.
        out.update({f"{limb}_{j}": list(v) for j, v in values.items()})
    return out


def elastic_block(design: Design, q_act, c: Compliances = Compliances(), joints: bool = True,
                  actuators: bool = True, pru_stroke: tuple[float, float] | None = None) -> dict:
    """The ``elastic`` mapping (joints and actuators, docs/format.md 3.4) at one pose.

    Args:
        q_act: ``(4,)`` actuator positions (m). joints, actuators: which compliances to add.

    Raises:
        InputError: as :func:`actuator_stiffness`.
    """
    out: dict = {}
    if joints:
        out["joints"] = {name: {"stiffness": value} for name, value in joint_stiffness(c).items()}
    if actuators:
        k = actuator_stiffness(design, np.asarray(q_act, float).reshape(4), c, pru_stroke)
        out["actuators"] = {f"{limb}_p": float(v) for limb, v in zip(LIMBS, k)}
    return out


def stroke_range_note(design: Design, c: Compliances = Compliances()) -> str:
    """One line on the drives' assumed geometry, for reports (mm)."""
    lo, hi = joint_limits(design)["pru3_p"]
    return (f"ball screw {c.screw_d * 1e3:g} mm x {c.lead * 1e3:g} mm lead (ball {c.ball_d * 1e3:g} mm); "
            f"UPR fixed-free, free length q - {c.upr_rod * 1e3:g} mm; PRU fixed-fixed over "
            f"{(hi - lo + 2 * c.pru_margin) * 1e3:.0f} mm")

