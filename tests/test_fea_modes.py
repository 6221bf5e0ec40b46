"""`pmstiff.fea.modes` (OpenSees eigen on the frame model) against the engine's `Mechanism.modes`."""

from __future__ import annotations

import re

import numpy as np
import pytest

from tests.conftest import require_module

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"


def _massive(name, payload_factor=200.0, **params):
    """A gallery machine with steel members (density) and a payload ``payload_factor`` × the members."""
    import pmstiff
    from pmstiff import gallery
    from pmstiff.core.inertia import member_mass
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
    fe = fea.modes(m, q, 6)
    print(f"{name}: engine {np.round(engine, 3)} Hz, FE {np.round(fe, 3)} Hz")
    assert np.abs(fe / engine - 1).max() <= 0.02


def test_heavy_members_show_their_own_modes():
    # Members at ~9 % of the moving mass: the FE's members bend below the engine's fourth mode,
    # which has no member modes; the three lowest (platform) modes still agree within 2 %.
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    m, _, _ = _massive("3-rps", 10.0)
    q = m.home
    engine, fe = m.modes(q).frequencies, fea.modes(m, q, 6)
    assert np.abs(fe[:3] / engine[:3] - 1).max() <= 0.02
    assert fe[3] < 0.8 * engine[3]


def test_rigid_platform_closed_form_fe():
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    from tests.test_modes import closed_form, rigid_ups
    m, g = rigid_ups()
    f = closed_form(g)[2]
    assert np.abs(fea.modes(m, m.home) / f - 1).max() <= 1e-5      # the joint penalty's error
