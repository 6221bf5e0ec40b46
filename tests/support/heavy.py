"""Machines whose members weigh: the gallery 3-RPS on steel-tube legs under a 27 kg platform, and one
steel tube clamped at the base and pinned at its tip (tests/core/test_member_modes.py, tests/fea)."""

from __future__ import annotations

import pmstiff
from pmstiff import gallery

TUBE = {"shape": "hollow_circle", "d": 0.032, "t": 0.003}


def tube_rps(platform_mass: float = 27.0):
    """The gallery 3-RPS with Ø32×3 steel-tube legs (1.41 kg each, 16 % of the platform) and its platform
    plate scaled to ``platform_mass`` (kg, inertia scaled with it)."""
    u, y = gallery.files("3-rps")
    y = y.replace("rod: {shape: solid_circle, d: 0.05}",
                  "rod: {" + ", ".join(f"{k}: {v}" for k, v in TUBE.items()) + "}")
    plate = 40.76854604040516
    assert f'<mass value="{plate!r}"/>' in u
    s = platform_mass / plate
    u = u.replace(f'<mass value="{plate!r}"/>', f'<mass value="{platform_mass!r}"/>')
    u = u.replace('ixx="0.8438027349477398"', f'ixx="{0.8438027349477398 * s!r}"')
    u = u.replace('iyy="0.8438027349477398"', f'iyy="{0.8438027349477398 * s!r}"')
    u = u.replace('izz="1.6848875668261194"', f'izz="{1.6848875668261194 * s!r}"')
    return pmstiff.Mechanism.from_texts(u, y)


def clamped_pinned_tube(L: float = 1.5, d: float = 0.03, t: float = 0.003):
    """One steel tube along z from the base (clamped: it starts on the base, a locked slider carries its
    tip) to a tip at height L held in translation by a ``3d`` closure to a base frame (pinned)."""
    urdf = ('<robot name="tube"><link name="base"/>'
            '<joint name="slide" type="prismatic"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint><link name="arm"/>'
            f'<joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0 0 {L!r}"/>'
            '</joint><link name="tip"/>'
            f'<joint name="anchor_joint" type="fixed"><parent link="base"/><child link="anchor"/>'
            f'<origin xyz="0 0 {L!r}"/></joint><link name="anchor"/></robot>')
    yaml = ("closed_loop: [[tip, anchor]]\ntype: [3d]\nname_mot: [slide]\nplatform: tip\nelastic:\n"
            "  materials: {steel: {E: 210.0e9, nu: 0.3, density: 7850.0}}\n"
            f"  members: [{{name: tube, from: base, to: tip, section: {{shape: hollow_circle, d: {d!r}, t: {t!r}}}, "
            "material: steel}]\n")
    return pmstiff.Mechanism.from_texts(urdf, yaml)
