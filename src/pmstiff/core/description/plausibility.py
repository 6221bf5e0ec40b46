"""Warnings for descriptions that are valid but look like a unit slip (docs/format.md 3.6).

The YAML's own sizes are checked as they are parsed (:mod:`pmstiff.core.description.elastic_spec`); here the
URDF's geometry and the sections against their members, once the Pinocchio model exists. Each
finding is one :class:`~pmstiff.errors.PmStiffWarning` that names the file.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin

from ... import units
from ...errors import PmStiffWarning
from .elastic_spec import LONG_M
from .urdf_check import parse_xml

__all__ = ["check", "section_width"]


def section_width(section) -> float:
    """The largest size across a section (m): its largest defining dimension (a diameter, a side)
    or, for a polygon, the larger side of its bounding box; at least the diameter of a circle of
    the same area."""
    sizes = [2.0 * np.sqrt(section.A / np.pi)]
    for key, value in section.dims:
        if key == "points":
            sizes.append(float(np.ptp(np.asarray(value, float), axis=0).max()))
        elif isinstance(value, (int, float)) and not isinstance(value, bool) and key != "mesh_size":
            sizes.append(float(value))
    return max(sizes)


def _largest_joint_offset(urdf_text: str) -> tuple[float, str] | None:
    """(length m, joint name) of the URDF joint whose ``<origin xyz>`` is the longest, or None."""
    root = parse_xml(urdf_text, "<urdf>")      # checked already (urdf_check): it parses
    found = []
    for joint in root.iter("joint"):
        origin = joint.find("origin")
        if origin is not None:
            try:
                xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
            except ValueError:
                continue
            found.append((float(np.linalg.norm(xyz)), joint.get("name", "?")))
    return max(found) if found else None


def check(mech) -> None:
    """Warn (PmStiffWarning) when a URDF's offsets look like millimetres (a joint's origin more than
    100 m from its parent link) or when a member's section is larger across than the member is long at
    the start configuration (a section in mm, or a member between the wrong frames)."""
    d, model = mech.description, mech.model
    far = _largest_joint_offset(d.urdf_text)
    if far is not None and far[0] > LONG_M:
        warnings.warn(f"{d.urdf_source}: joint {far[1]!r} is {far[0]:g} m from its parent link (its <origin>, "
                      f"over {LONG_M:g} m); URDF lengths are in m (a URDF written in mm?)",
                      PmStiffWarning, stacklevel=3)
    _check_home(mech)
    if not mech.members:
        return
    q = mech.linkage.start
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    for m in mech.members:
        a, b = (data.oMf[mech.frame_id(f)].translation for f in (m.from_frame, m.to_frame))
        length = float(np.linalg.norm(b - a))
        width = max(section_width(sec) for _, sec in m.segments)
        if width > length:
            warnings.warn(f"{d.source}: member {m.name!r}: its section is {width:g} m across, more than the "
                          f"member's length {length:g} m (from {m.from_frame} to {m.to_frame}); section sizes "
                          "are in m (a section in mm?), and a beam model needs a section smaller than "
                          "its length", PmStiffWarning, stacklevel=3)
        _check_segments(d.source, m, length)


def _check_home(mech) -> None:
    """One warning for the ``home`` values that look like a unit slip: turning joints' past 2π (degrees?),
    sliding ones' over 100 machine sizes and 100 m (mm?)."""
    d, model = mech.description, mech.model
    turns, slides = [], []
    for name, value in d.home:
        joint = model.joints[model.getJointId(name)]
        if joint.nv != 1:                                 # one coordinate (a continuous joint's cos, sin: nq 2)
            continue
        if not joint.shortname().startswith("JointModelP"):      # a turning joint
            turns += [f"{name} = {value:g}"] if units.past_a_turn(value) else []
        elif units.far_beyond(value, mech.length_scale):
            slides.append(f"{name} = {value:g}")
    if turns:
        warnings.warn(f"{d.source}: key home: {', '.join(turns)} rad, past 2π: home values of turning joints are in "
                      "rad (in degrees?)", PmStiffWarning, stacklevel=3)
    if slides:
        warnings.warn(f"{d.source}: key home: {', '.join(slides)} m, over 100 times the machine's size "
                      f"({mech.length_scale:.3g} m): home values of sliding joints are in m (in mm?)",
                      PmStiffWarning, stacklevel=3)


def _check_segments(source: str, m, length: float) -> None:
    """A stepped member's lengths against its length at the start: segments before the last that leave it no
    room (every evaluation there fails), or a last segment's `length` that the member does not have (the last
    segment takes the rest: the value has no effect)."""
    if len(m.segments) < 2:
        return
    where = f"{source}: member {m.name!r}"
    before = sum(seg for seg, _ in m.segments[:-1])
    if before >= length * (1 - 1e-12):
        warnings.warn(f"{where}: its segments before the last add up to {before:g} m, at least the member's "
                      f"length {length:g} m at the start configuration ({m.from_frame} to {m.to_frame}): the "
                      "last has no length left, and the stiffness fails at such a pose; expected lengths that "
                      "add up to less than the member", PmStiffWarning, stacklevel=4)
        return
    last = m.segments[-1][0]
    if last is not None and abs(before + last - length) > 1e-9 * max(1.0, length):
        warnings.warn(f"{where}: segments[{len(m.segments) - 1}].length = {last:g} m has no effect: the last "
                      f"segment takes the rest of the member, {length - before:g} m at the start configuration; "
                      "expected no `length` on the last segment, or lengths that add up to the member's",
                      PmStiffWarning, stacklevel=4)
