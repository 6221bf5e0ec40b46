"""`pmstiff.fea.modes` (OpenSees eigen on the frame model) against the engine's `Mechanism.modes`."""

from __future__ import annotations

import re

import numpy as np
import pytest

from tests.support import require_module

pytestmark = pytest.mark.fe
HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"


def _massive(name, payload_factor=200.0, **params):
    """A gallery machine with steel members (density) and a payload ``payload_factor`` × the members."""
    import pmstiff
    from pmstiff import gallery
    from pmstiff.core.loads.inertia import member_mass
    u, y = gallery.files(name, **params)
    y = re.sub(r"nu: ([0-9.]+)\}", r"nu: \1, density: 7850.0}", y)
    plain = pmstiff.Mechanism.from_texts(u, y)
    members = sum(member_mass(plain, m, plain.home) for m in plain.members)
    pay = payload_factor * members
    y += (f"payload: {{mass: {pay!r}, com: [0.01, -0.02, 0.03], "
          f"inertia: [{pay * 0.01!r}, {pay * 0.012!r}, {pay * 0.02!r}, 0, 0, 0]}}\n")
    return pmstiff.Mechanism.from_texts(u, y), members, pay


@pytest.mark.parametrize("name, params", [("2upr-2pru", {}), ("6-ups", {"scale": 0.2}), ("3-rps", {}),
                                          ("3-prs", {}), ("tricept", {}), ("exechon", {}), ("delta", {})])
def test_light_members_match_fe(name, params):
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    m, members, pay = _massive(name, **params)
    assert members > 0 and members <= 0.1 * (members + pay)
    q = m.home
    engine = m.modes(q).frequencies
    fe = fea.modes(m, q, 6).frequencies
    print(f"{name}: engine {np.round(engine, 3)} Hz, FE {np.round(fe, 3)} Hz")
    assert np.abs(fe / engine - 1).max() <= 0.02


def test_heavy_members_show_their_own_modes():
    # Members at ~9 % of the moving mass: the FE's members bend below the light-member model's fourth
    # mode (elements=0: the members' mass on their ends, no member modes), whose three lowest (platform)
    # modes still agree within 2 %. The default (members over 2 %: springs in a row carrying their mass)
    # has the member modes too, and names them.
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    m, _, _ = _massive("3-rps", 10.0)
    q = m.home
    light, fe = m.modes(q, elements=0).frequencies, fea.modes(m, q, 6)
    assert np.abs(fe.frequencies[:3] / light[:3] - 1).max() <= 0.02
    assert fe.frequencies[3] < 0.8 * light[3]
    engine = m.modes(q)
    assert engine.elements > 0 and np.abs(engine.frequencies / fe.frequencies - 1).max() <= 0.01
    assert engine.member[:3] == (None,) * 3 and all(engine.member[3:])
    assert np.abs(engine.platform_share - fe.platform_share).max() <= 0.01


def test_rigid_platform_closed_form_fe():
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    from tests.core.test_modes import closed_form, rigid_ups
    m, g = rigid_ups()
    f = closed_form(g)[2]
    assert np.abs(fea.modes(m, m.home).frequencies / f - 1).max() <= 1e-5      # the joint penalty's error


def _cantilever(L=0.8, d=0.03, M=10.0, density: float | None = 7850.0):
    """One steel member clamped at the base, a tip mass M on its free end (a locked slider between)."""
    import pmstiff
    r = 0.01
    urdf = ('<robot name="cantilever"><link name="base"/>'
            '<joint name="slide" type="prismatic"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint><link name="arm"/>'
            f'<joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0 0 {L!r}"/>'
            f'</joint><link name="tip"><inertial><origin xyz="0 0 0"/><mass value="{M!r}"/>'
            f'<inertia ixx="{M * r * r!r}" iyy="{M * r * r!r}" izz="{M * r * r!r}" ixy="0" ixz="0" iyz="0"/>'
            '</inertial></link></robot>')
    yaml = ("closed_loop: []\nname_mot: [slide]\nplatform: tip\nelastic:\n"
            "  materials: {steel: {E: 210.0e9, nu: 0.3" + ("" if density is None else f", density: {density!r}")
            + "}}\n"
            f"  members: [{{name: arm, from: base, to: tip, section: {{shape: solid_circle, d: {d!r}}}, "
            "material: steel}]\n")
    return pmstiff.Mechanism.from_texts(urdf, yaml)


def test_lumping_error_in_bending_as_documented():
    # docs/format.md 3.7: the light-member model's bar (elements=0: linear interpolation) puts m/3 at the tip in bending where
    # the cantilever's cubic shape gives 33/140·m: the engine's bending frequency is low by about
    # 0.05·m/M. The FE (16 consistent-mass elements) is the beam's exact answer here.
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    m = _cantilever()
    bar = 7850.0 * np.pi * 0.03 ** 2 / 4 * 0.8
    ratio = bar / 10.0
    engine, fe = m.modes(m.home, 2, elements=0).frequencies, fea.modes(m, m.home, 2, elements=16).frequencies
    want = np.sqrt((1 + ratio / 3) / (1 + 33 / 140 * ratio))    # Rayleigh, tip mass + bar
    assert np.allclose(fe / engine, want, rtol=2e-3)
    assert 0.04 * ratio < fe[0] / engine[0] - 1 < 0.06 * ratio
    # Without the bar's mass both are the tip mass on the Timoshenko cantilever.
    light = _cantilever(density=None)
    assert np.allclose(fea.modes(light, light.home, 2).frequencies, light.modes(light.home, 2).frequencies,
                       rtol=1e-5)
