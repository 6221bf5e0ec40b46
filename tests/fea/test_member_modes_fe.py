"""Heavy members against OpenSees (`fea.modes`, consistent Timoshenko beam mass): the engine's members as
springs in a row carrying their mass, member modes included; `fea.modes`' record and its count bound."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff.errors import InputError
from tests.support import require_module
from tests.support.heavy import tube_rps

pytestmark = pytest.mark.fe
HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"


def test_heavy_legs_agree_with_the_fe_member_modes_included():
    # Steel-tube legs at 16 % of a 27 kg platform: the light-member model is 0.4–1.1 % off the platform's
    # sways and spin and has no leg mode; 16 springs per leg give the FE's 18 lowest modes (12 of them the
    # legs' own) within 1 %, the same energy shares, and name the legs' modes.
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    m = tube_rps()
    q = m.home
    fe = fea.modes(m, q, 18, elements=8)
    engine = m.modes(q, 18, elements=16)
    assert np.abs(engine.frequencies / fe.frequencies - 1).max() <= 0.01
    assert np.abs(engine.platform_share - fe.platform_share).max() <= 0.01
    member_modes = fe.platform_share < 0.5
    assert member_modes.sum() == 12
    assert [name is not None for name in engine.member] == list(member_modes)
    light = m.modes(q, 6, elements=0).frequencies
    assert 0.003 < np.abs(light[:3] / fe.frequencies[:3] - 1).max() < 0.02 and light[3] > fe.frequencies[3]
    # The platform's shapes at o: the same motion (a pair of equal sways may turn within itself)
    for k in (2, 9):
        assert abs(engine.shapes[k] @ fe.shapes[k]) == pytest.approx(np.linalg.norm(fe.shapes[k]) ** 2, rel=0.02)


def test_fe_modes_record_and_its_count_bound():
    # Issue 24 3.8/5.7: count=100 gave 2.13e153 Hz, count=1000 "See log file". Now the count is bounded by
    # the modes with mass and every returned mode is a physical one; the record is the engine's.
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea, gallery
    m = gallery.build("6-ups")
    q = m.home
    with pytest.raises(InputError, match=r"count = 1000: the FE model of .* has (\d+) modes with mass"):
        fea.modes(m, q, 1000)
    many = fea.modes(m, q, 100)
    f = many.frequencies
    assert np.isfinite(f).all() and np.all(np.diff(f) >= 0) and f[-1] < 1e4
    first = fea.modes(m, q, 6)
    assert np.allclose(first.frequencies, f[:6], rtol=1e-9)
    assert first.dq is None and first.columns == () and first.elements == 4 and first.error is None
    # its legs bend at 10 Hz, below the platform: the engine (16 springs per leg) has them too
    engine = m.modes(q, 6)
    assert np.abs(engine.frequencies / first.frequencies - 1).max() <= 0.005
    assert np.all(first.platform_share < 0.01) and all(engine.member)


def test_fe_shapes_are_mass_normalised_platform_twists():
    # A rigid platform on massless compliant legs: Sᵀ·M_o·S = 1 and K_M·s = ω²·M_o·s for the FE's shapes too.
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    from tests.core.test_modes import closed_form, rigid_ups
    m, g = rigid_ups()
    K, M_o, f = closed_form(g)
    modes = fea.modes(m, m.home)
    S = modes.shapes
    assert np.abs(S @ M_o @ S.T - np.eye(6)).max() <= 1e-4
    w2 = (2 * np.pi * modes.frequencies) ** 2
    assert np.abs(S @ K - w2[:, None] * (S @ M_o)).max() <= 1e-4 * w2.max() * np.abs(S @ M_o).max()
    assert np.allclose(modes.platform_share, 1.0, rtol=1e-6)


@pytest.mark.parametrize("name", ["2upr-2pru", "6-ups", "3-rps", "3-prs", "tricept", "exechon", "delta"])
def test_the_default_modes_of_every_gallery_machine_agree_with_the_fe(name):
    # The gallery's steel members weigh 4–18 % of the moving mass, so the default refines (springs in a row
    # carrying their mass); its six lowest modes, member modes included, against the FE's six lowest.
    require_module("openseespy.opensees", HINT)
    import warnings

    from pmstiff import fea, gallery
    m = gallery.build(name)
    q = m.home
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        engine = m.modes(q, 6)
    fe = fea.modes(m, q, 6, elements=8)
    assert engine.elements >= 1 and engine.error.max() < 0.005
    assert np.abs(engine.frequencies / fe.frequencies - 1).max() < 0.01
