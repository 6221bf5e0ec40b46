"""Sections, materials and member compliances against closed forms and the paper machine's beam."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pmstiff import Design, InputError
from pmstiff.core.elasticity.elastic import Material, make_section, member_compliance, section_frame
from pmstiff.machines.upr_pru.beam_compliance import beam_compliance

E, NU = 200.0e9, 0.29
STEEL = Material.from_moduli("steel", E, nu=NU)


def _tip(section, L=0.8, axis=(0.3, -0.5, 0.8), y_hint=(1.0, 0.2, 0.0), segments=None):
    """Compliance at the tip of a cantilever, in its own principal axes (x axial, y, z)."""
    s = np.asarray(axis) / np.linalg.norm(axis)
    a = np.array([[0.1, 0.2, -0.3]])
    b = a + L * s
    R = section_frame(a, b, np.array([y_hint]))
    C = member_compliance(a, b, b, R, segments or ((None, section),), STEEL)[0]
    X = np.zeros((6, 6))
    X[:3, :3] = X[3:, 3:] = R[0]
    return X.T @ C @ X, L


def test_solid_circle_equals_paper_beam_compliance():
    design = Design(d=0.043, E=E, G=78e9, nu=NU)
    sec = make_section({"shape": "solid_circle", "d": design.d, "shear_coefficient": design.k_shear}, "t")
    mat = Material.from_moduli("m", design.E, nu=design.nu, G=design.G)
    rng = np.random.default_rng(0)
    A, B, o = rng.normal(size=(3, 20, 3))
    R = section_frame(B, A, rng.normal(size=(20, 3)))
    C = member_compliance(B, A, o, R, ((None, sec),), mat)
    C_ref = beam_compliance(design, A, B, o)
    assert np.abs(C - C_ref).max() / np.abs(C_ref).max() < 1e-14


@pytest.mark.parametrize("spec", [
    {"shape": "solid_rectangle", "b": 0.04, "h": 0.07},
    {"shape": "hollow_rectangle", "b": 0.05, "h": 0.08, "t": 0.004},
    {"shape": "hollow_circle", "d": 0.06, "t": 0.005},
    {"shape": "explicit", "A": 3e-4, "Iy": 2e-8, "Iz": 5e-8, "J": 4e-8, "ky": 0.7, "kz": 0.6},
])
def test_cantilever_closed_forms(spec):
    sec = make_section(spec, "t")
    C, L = _tip(sec)
    G = STEEL.G
    ky, kz = sec.shear_coefficients(NU)
    assert C[0, 0] == pytest.approx(L / (E * sec.A), rel=1e-12)
    # A force along y bends about z (Iz); along z about y (Iy); shear deflection L/(k·G·A).
    assert C[1, 1] == pytest.approx(L**3 / (3 * E * sec.Iz) + L / (ky * G * sec.A), rel=1e-12)
    assert C[2, 2] == pytest.approx(L**3 / (3 * E * sec.Iy) + L / (kz * G * sec.A), rel=1e-12)
    assert C[3, 3] == pytest.approx(L / (G * sec.J), rel=1e-12)
    assert C[4, 4] == pytest.approx(L / (E * sec.Iy), rel=1e-12)
    assert C[5, 5] == pytest.approx(L / (E * sec.Iz), rel=1e-12)
    # Tip force along z turns the tip about −y: θy = −L²/(2EIy)·Fz; along y about +z.
    assert C[4, 2] == pytest.approx(-L**2 / (2 * E * sec.Iy), rel=1e-12)
    assert C[5, 1] == pytest.approx(L**2 / (2 * E * sec.Iz), rel=1e-12)
    off = C.copy()
    for i, j in [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5), (4, 2), (2, 4), (5, 1), (1, 5)]:
        off[i, j] = 0
    assert np.abs(off).max() < 1e-12 * np.abs(C).max()


def test_section_properties():
    b = 0.03
    sq = make_section({"shape": "solid_rectangle", "b": b, "h": b}, "t")
    assert sq.J == pytest.approx(0.1406 * b**4, rel=1e-3)                 # Saint-Venant, square
    thin = make_section({"shape": "solid_rectangle", "b": 0.1, "h": 0.001}, "t")
    assert thin.J == pytest.approx(0.1 * 0.001**3 / 3, rel=0.01)          # thin strip b·t³/3
    tube = make_section({"shape": "hollow_circle", "d": 0.1, "d_inner": 0.09}, "t")
    assert tube.A == pytest.approx(math.pi * (0.1**2 - 0.09**2) / 4)
    k_thin = 2 * (1 + NU) / (4 + 3 * NU)                                  # Cowper's thin tube limit
    thin_tube = make_section({"shape": "hollow_circle", "d": 0.1, "d_inner": 0.0999}, "t")
    assert thin_tube.shear_coefficients(NU)[0] == pytest.approx(k_thin, rel=1e-3)
    solid = make_section({"shape": "solid_circle", "d": 0.05}, "t")
    assert solid.shear_coefficients(0.33)[0] == pytest.approx(0.8886, abs=5e-5)
    box = make_section({"shape": "hollow_rectangle", "b": 0.1, "h": 0.1, "t": 0.005}, "t")
    assert box.J == pytest.approx(4 * 0.095**4 * 0.005 / (4 * 0.095), rel=1e-12)   # Bredt 4·Am²·t/p
    assert Material.from_moduli("m", 210e9, nu=0.3).G == pytest.approx(210e9 / 2.6)


def test_stepped_member_closed_form():
    s1 = make_section({"shape": "solid_circle", "d": 0.05}, "t")
    s2 = make_section({"shape": "solid_circle", "d": 0.03}, "t")
    L, L1 = 0.9, 0.35
    C, _ = _tip(None, L=L, segments=((L1, s1), (None, s2)))
    G = STEEL.G
    k1, k2 = s1.shear_coefficients(NU)[0], s2.shear_coefficients(NU)[0]
    # Tip force: ∫ (L − x)²/EI dx + ∫ dx/kGA over each uniform part.
    bend = ((L**3 - (L - L1) ** 3) / (3 * E * s1.Iy) + (L - L1) ** 3 / (3 * E * s2.Iy))
    shear = L1 / (k1 * G * s1.A) + (L - L1) / (k2 * G * s2.A)
    assert C[2, 2] == pytest.approx(bend + shear, rel=1e-12)
    assert C[0, 0] == pytest.approx(L1 / (E * s1.A) + (L - L1) / (E * s2.A), rel=1e-12)
    same, _ = _tip(None, L=L, segments=((L1, s1), (None, s1)))
    uniform, _ = _tip(s1, L=L)
    np.testing.assert_allclose(same, uniform, rtol=1e-12, atol=1e-12 * np.abs(uniform).max())


@pytest.mark.parametrize("spec, match", [
    ({"shape": "triangle", "a": 1.0}, "shape"),
    ({"shape": "solid_circle"}, "missing key `d`"),
    ({"shape": "solid_circle", "d": -0.01}, r"t\.d"),
    ({"shape": "solid_circle", "d": 0.01, "t": 0.001}, "unknown key"),
    ({"shape": "hollow_circle", "d": 0.01, "t": 0.006}, "inner diameter"),
    ({"shape": "hollow_rectangle", "b": 0.01, "h": 0.02, "t": 0.006}, "thinner"),
])
def test_bad_sections(spec, match):
    with pytest.raises(InputError, match=match):
        make_section(spec, "t")


def test_segments_longer_than_member():
    s1 = make_section({"shape": "solid_circle", "d": 0.05}, "t")
    with pytest.raises(InputError, match="add up"):
        _tip(None, L=0.5, segments=((0.6, s1), (None, s1)))
