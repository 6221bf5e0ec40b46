"""`pmstiff.fea.deformation(..., gravity=...)` (beam self-weight as uniform element loads, body weights at
their COMs on their parts) against the engine's `Mechanism.deformation(..., gravity=...)`: a second
method, on the gallery machines with their assumed masses and with a payload off the platform origin."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff.errors import InputError
from tests.support import require_module

pytestmark = pytest.mark.fe          # every test here builds OpenSees models

HINT = "pip install 'pmstiff[fea]' and apt-get install libblas3 liblapack3"
G = (0.3, -0.5, -9.81)                       # m/s², base axes: not only along -z
W = np.array([10.0, -20.0, -300.0, 5.0, 0.0, 2.0])


def _check(m, q, w):
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea
    from pmstiff.fea import relative_errors
    engine, fe = m.deformation(q, w, gravity=G), fea.deformation(m, q, w, gravity=G)
    # the weight is a real part of the load here, not round-off beside the wrench
    assert np.abs(engine - m.deformation(q, w)).max() > 0.05 * np.abs(engine).max()
    err = max(relative_errors(fe, engine, length=m.length_scale))
    print(f"{m.name}: FE vs engine with the weight {err:.2e}")
    assert err <= 1e-4


@pytest.mark.parametrize("name", ["2upr-2pru", "6-ups", "3-rps", "3-prs", "tricept", "exechon", "delta"])
def test_fe_weight_matches_engine_on_the_gallery(name):
    from pmstiff import gallery
    m = gallery.build(name)
    assert any(mem.material.density for mem in m.members)
    _check(m, m.home, 0.1 * W)


def test_fe_weight_of_a_payload_off_the_platform_origin():
    import pmstiff
    from pmstiff import gallery
    u, y = gallery.files("3-rps")
    y += "payload: {mass: 80.0, com: [0.06, -0.04, 0.1], inertia: [0.8, 1.0, 1.2, 0.0, 0.0, 0.0]}\n"
    m = pmstiff.Mechanism.from_texts(u, y)
    q = m.assemble(task={"z": 0.65, "rx": np.radians(5), "ry": np.radians(-3)})
    _check(m, q, W)
    from pmstiff import fea
    # the payload's weight is in both: it changes the FE's answer by what it changes the engine's
    plain = gallery.build("3-rps")
    dfe = fea.deformation(m, q, 0 * W, gravity=G) - fea.deformation(plain, q, 0 * W, gravity=G)
    den = m.deformation(q, 0 * W, gravity=G) - plain.deformation(q, 0 * W, gravity=G)
    assert np.abs(dfe - den).max() <= 1e-4 * np.abs(den).max()


def test_fe_without_gravity_is_unchanged():
    require_module("openseespy.opensees", HINT)
    from pmstiff import fea, gallery
    m = gallery.build("3-rps")
    assert np.array_equal(fea.deformation(m, m.home, W, gravity=None), fea.deformation(m, m.home, W))
    with pytest.raises(InputError, match="gravity"):
        fea.deformation(m, m.home, W, gravity=(0, -9.81))
