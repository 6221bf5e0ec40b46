"""The text of ``pmstiff check``: what a description means once loaded."""

from __future__ import annotations

import numpy as np

from ..errors import PmStiffError
from .kinematics.mobility import member_carries


def summary(mech) -> str:
    """Limbs, joints, closures, mobility at the home pose, members and their compliances."""
    model = mech.model
    lines = [f"mechanism {mech.name!r} ({mech.description.source})",
             f"  tree: {model.njoints - 1} joints, nq = {model.nq}, nv = {model.nv}, "
             f"{len(model.frames)} frames"]
    lines.append("  limbs (chains from the base; a 3d closure acts as an S joint):")
    ends = {}
    for c in mech.closures:
        for f in (c.frame1, c.frame2):
            ends.setdefault(int(model.frames[mech.frame_id(f)].parentJoint), []).append((f, c.kind))
    for leaf in _leaves(model):
        chain = [model.names[j] for j in model.supports[leaf] if j > 0]
        kinds = "".join(_kind(model, model.getJointId(n)) for n in chain)
        closes = list(dict.fromkeys(f"{kind} closure at {f}" for f, kind in ends.get(leaf, [])))
        if mech.platform_frame is not None and \
                int(model.frames[mech.frame_id(mech.platform_frame)].parentJoint) in model.supports[leaf]:
            closes.insert(0, f"carries the platform frame {mech.platform_frame}")
        else:
            kinds += "S" * sum(1 for t in closes if t.startswith("3d"))
        lines.append(f"    {kinds:<8} {' -> '.join(chain)}" + (f"  ({'; '.join(closes)})" if closes else ""))
    lines.append(f"  actuators: {', '.join(mech.actuators) or 'none'}")
    lines.append("  closures:")
    for c in mech.closures:
        lines.append(f"    {c.kind}: {c.frame1} = {c.frame2}")
    lines.append(f"  platform frame: {mech.platform_frame}")
    tool = mech.description.tool
    if tool is not None:
        lines.append(f"  tool point: frame {tool.frame}" if tool.frame is not None else
                     "  tool point: offset (" + ", ".join(f"{1e3 * v:g}" for v in tool.offset)
                     + ") mm from the platform frame" + (f", rpy ({', '.join(f'{v:g}' for v in tool.rpy)}) rad"
                                                          if any(tool.rpy) else ""))
    if mech.task is not None:
        lines.append(f"  task coordinates: {', '.join(mech.task.coordinates)} "
                     f"(rotation order {mech.task.rotation_order}, frame {mech.task.frame})")
    try:
        q = mech.home
        lines.append(f"  home pose: closure residual {mech.closure_residual(q):.2e} (m | rad)")
        if mech.platform_frame is not None:
            mob = mech.mobility(q)
            lines.append(f"  mobility at home: {mob.free} DoF with actuators free, {mob.locked} locked")
    except PmStiffError as exc:
        lines.append(f"  home pose: not assembled ({exc})")
        q = None
    missing = mech.describe_missing_elastic()
    if missing:
        lines.append(f"  elastic data: none. {missing}")
        return "\n".join(lines) + "\n"
    lines.append("  flexible members:" if mech.members else "  flexible members: none (rigid links)")
    for m in mech.members:
        lines.append(f"    {m.name}: {m.from_frame} -> {m.to_frame}, {len(m.segments)} segment(s), "
                     f"E = {m.material.E:.4g} Pa, G = {m.material.G:.4g} Pa")
        joints, frames, platform = member_carries(mech, m)
        moved = ([f"joints {', '.join(joints)}"] if joints else []) + \
            ([f"closure frames {', '.join(frames)}"] if frames else []) + \
            ([f"the platform frame {mech.platform_frame}"] if platform else [])
        lines.append(f"      carries {'; '.join(moved)}")
        if q is not None:
            try:
                lines.append("      " + member_summary(mech, m, q))
            except PmStiffError as exc:
                lines.append(f"      ({exc})")
    for name, K in mech.joint_stiffness.items():
        lines.append(f"  compliant joint {name}: stiffness diag {np.diag(K).tolist()} (N/m, N·m/rad)")
    for name, k in mech.actuator_stiffness.items():
        lines.append(f"  compliant actuator {name}: k = {k:.4g} "
                     f"{'N/m' if _kind(model, model.getJointId(name)) == 'P' else 'N·m/rad'}")
    return "\n".join(lines) + "\n"


def _leaves(model) -> list[int]:
    parents = {int(model.parents[j]) for j in range(1, model.njoints)}
    return [j for j in range(1, model.njoints) if j not in parents]


def _kind(model, j: int) -> str:
    short = model.joints[j].shortname()
    if "Spherical" in short:
        return "S"
    if "Universal" in short:
        return "U"
    if short.startswith("JointModelP"):
        return "P"
    return "R"


def member_summary(mech, member, q) -> str:
    """Length and elementary stiffnesses of a member at ``q``: EA/L, 3EI/L³ (tip), GJ/L."""
    a = mech.placement(q, member.from_frame).translation
    b = mech.placement(q, member.to_frame).translation
    L = float(np.linalg.norm(b - a))
    E, G = member.material.E, member.material.G
    # Segment by segment (the last takes the rest): the series axial and torsional flexibilities, and the
    # tip's under a transverse force, ∫(L − x)²/EI dx = Σ ((L − s₀)³ − (L − s₁)³) / 3EI.
    axial = torsion = bend_y = bend_z = 0.0
    s0 = 0.0
    for k, (seg, sec) in enumerate(member.segments):
        s1 = L if seg is None or k == len(member.segments) - 1 else min(s0 + seg, L)
        axial += (s1 - s0) / (E * sec.A)
        torsion += (s1 - s0) / (G * sec.J)
        cube = ((L - s0) ** 3 - (L - s1) ** 3) / 3
        bend_y, bend_z = bend_y + cube / (E * sec.Iy), bend_z + cube / (E * sec.Iz)
        s0 = s1
    stepped = f", {len(member.segments)} segments in series" if len(member.segments) > 1 else ""
    return (f"length {L * 1e3:.4g} mm{stepped}: axial EA/L = {1 / axial:.4g} N/m, bending 3EI/L^3 = "
            f"{1 / bend_y:.4g} / {1 / bend_z:.4g} N/m (about y / z), torsion GJ/L = {1 / torsion:.4g} N·m/rad")
