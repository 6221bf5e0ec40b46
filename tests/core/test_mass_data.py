"""Mass data (docs/format.md 3.7): URDF inertials, member density, payload; parsing and `check`."""

from __future__ import annotations

import numpy as np
import pytest

import pmstiff
from pmstiff.core.loads.inertia import bar_coefficients, link_inertias, member_mass
from pmstiff.errors import InputError
from tests.support.machines import ups6

PLATFORM_INERTIAL = ('<link name="platform"><inertial><origin xyz="0.01 0.02 0.03"/><mass value="20"/>'
                     '<inertia ixx="0.5" iyy="0.6" izz="0.9" ixy="0" ixz="0" iyz="0"/></inertial></link>')
STEEL = "{E: 210000000000.0, nu: 0.3}"


def _texts(density=True, payload="payload: {mass: 3.0, com: [0, 0, 0.1], inertia: [0.01, 0.01, 0.02, 0, 0, 0]}\n"):
    u, y, g = ups6()
    u = u.replace('<link name="platform"/>', PLATFORM_INERTIAL)
    if density:
        y = y.replace(STEEL, "{E: 210000000000.0, nu: 0.3, density: 7850.0}")
    return u, y + payload, g


def test_masses_by_part_in_check():
    u, y, g = _texts()
    m = pmstiff.Mechanism.from_texts(u, y)
    L = np.linalg.norm(g["P"] - g["B"], axis=1)
    legs = 7850.0 * np.pi * g["d"] ** 2 / 4 * L.sum()
    q = m.home
    assert sum(member_mass(m, mem, q) for mem in m.members) == pytest.approx(legs, rel=1e-12)
    text = m.summary()
    assert "bodies (URDF <inertial>): 20 kg" in text
    assert f"members (density, 6 of 6): {legs:.6g} kg" in text
    assert "payload: 3 kg on platform" in text
    assert f"total: {20 + 3 + legs:.6g} kg" in text
    assert m.description.payload.inertia == ((0.01, 0, 0), (0, 0.01, 0), (0, 0, 0.02))


def test_hung_link_keeps_its_own_inertia():
    # The platform link hangs from leg0_top by a fixed joint: its inertia stays on that frame.
    u, y, _ = _texts(False, "")
    m = pmstiff.Mechanism.from_texts(u, y)
    (fid, link, I), = link_inertias(m.model)
    assert link == "platform" and m.model.frames[fid].name == "platform_mount"
    assert I.mass == 20.0 and np.allclose(I.lever, [0.01, 0.02, 0.03])
    assert np.allclose(I.inertia, np.diag([0.5, 0.6, 0.9]))


def test_stepped_bar_coefficients():
    # Two segments, areas 2 and 1 over [0, 0.3] and [0.3, 1]: against a fine midpoint quadrature.
    pieces, L, rho = [(0.0, 0.3, 2.0), (0.3, 1.0, 1.0)], 1.0, 3.0
    s = (np.arange(200000) + 0.5) / 200000
    A = np.where(s < 0.3, 2.0, 1.0)
    want = [np.mean(rho * A * (1 - s) ** 2), np.mean(rho * A * s * (1 - s)), np.mean(rho * A * s ** 2)]
    assert np.allclose(bar_coefficients(pieces, rho, L), want, rtol=1e-8)
    caa, cab, cbb = bar_coefficients(pieces, rho, L)
    assert caa + 2 * cab + cbb == pytest.approx(rho * (0.3 * 2 + 0.7), rel=1e-14)


@pytest.mark.parametrize("payload, key", [
    ("payload: {mass: -1}\n", "payload.mass"),
    ("payload: {mass: 1, inertia: [1, 1, 5, 0, 0, 0]}\n", "payload.inertia"),
    ("payload: {mass: 1, inertia: [[1, 0, 0], [0, 1, 0]]}\n", "payload.inertia"),
    ("payload: {mass: 1, com: [0, 1]}\n", "payload.com"),
    ("payload: {mass: 1, frame: nope}\n", "payload.frame"),
    ("payload: {mas: 1}\n", "payload: unknown key"),
    ("payload: 3\n", "key payload"),
])
def test_bad_payload(payload, key):
    u, y, _ = _texts(False, payload)
    with pytest.raises(InputError, match=key):
        pmstiff.Mechanism.from_texts(u, y).summary()


def test_bad_density():
    u, y, _ = _texts(False, "")
    y = y.replace(STEEL, "{E: 210000000000.0, nu: 0.3, density: -7850.0}")
    with pytest.raises(InputError, match="materials.steel.density"):
        pmstiff.Mechanism.from_texts(u, y)
