"""Beam deflection maths of the deformed-shape drawing against closed forms and strain energy."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import InputError
from pmstiff.machines.upr_pru.beam_shape import cantilever, limb_wrenches, wrench_at
from pmstiff.machines.upr_pru.compliance import beam_compliance
from pmstiff.machines.upr_pru.stiffness import deformation, evaluate
from tests.support.viewer import CASE3, POSE3


# -- beam maths ----------------------------------------------------------------------------
def test_cantilever_tip_force_closed_form(design):
    L, P = 0.67, 250.0
    EI, kGA = design.E * design.inertia, design.G * design.k_shear * design.area
    bd = cantilever(design, [0, 0, 0], [0, 0, L], [P, 0, 0], [0, 0, 0], n=31)
    x = bd.x * L
    assert bd.u[-1, 0] == pytest.approx(P * L**3 / (3 * EI) + P * L / kGA, rel=1e-12)
    assert bd.theta[-1, 1] == pytest.approx(P * L**2 / (2 * EI), rel=1e-12)        # end slope
    np.testing.assert_allclose(bd.u[:, 0], P * (L * x**2 / 2 - x**3 / 6) / EI + P * x / kGA,
                               rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(bd.u[:, 1:], 0.0, atol=1e-20)
    assert bd.u[-1, 0] == pytest.approx(3.902e-4, rel=1e-3)  # by hand: 389.0 µm bending + 1.2 µm shear
    np.testing.assert_allclose(bd.points[[0, -1]], [[0, 0, 0], [0, 0, L]], atol=1e-15)


def test_cantilever_tip_moment_axial_and_torsion(design):
    L, Mo, N, T = 0.5, 40.0, 1e4, 30.0
    EI, EA, GJ = design.E * design.inertia, design.E * design.area, design.G * design.polar_inertia
    bd = cantilever(design, [0.1, 0.2, 0.0], [0.1, 0.2 + L, 0.0], [0, N, 0], [Mo, T, 0])
    # A moment about +x turns the +y beam's tip towards +z: u = M×s·L²/2EI, θ = M·L/EI.
    np.testing.assert_allclose(bd.u[-1], [0.0, N * L / EA, Mo * L**2 / (2 * EI)], rtol=1e-12)
    np.testing.assert_allclose(bd.theta[-1], [Mo * L / EI, T * L / GJ, 0.0], rtol=1e-12)


def test_cantilever_agrees_with_strain_energy_compliance(design):
    """Tip displacement and rotation = C_beam·w (compliance.py, the Hessian of the energy)."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        B = rng.normal(size=3)
        A, o, w = B + 0.5 * rng.normal(size=3), B + rng.normal(size=3), 200 * rng.normal(size=6)
        twist = beam_compliance(design, A, B, o) @ w                   # at o, base axes
        f, m = wrench_at(w, o, A)
        bd = cantilever(design, B, A, f, m)
        np.testing.assert_allclose(bd.u[-1], twist[:3] + np.cross(twist[3:], A - o), rtol=1e-10)
        np.testing.assert_allclose(bd.theta[-1], twist[3:], rtol=1e-10)


def test_limb_shares_sum_to_the_external_wrench(design):
    D = deformation(design, *POSE3, CASE3["wrench"])
    s = evaluate(design, *POSE3)
    shares = limb_wrenches(s.W_L, s.C_L, D)
    np.testing.assert_allclose(shares.sum(0), CASE3["wrench"], rtol=1e-9, atol=1e-9)   # K_M·D_M = W_M
    assert np.abs(shares).max() > 100.0            # overconstrained: limbs carry more than W_M


def test_cantilever_rejects_bad_input(design):
    with pytest.raises(InputError, match="coincide"):
        cantilever(design, [0, 0, 1], [0, 0, 1], [1, 0, 0], [0, 0, 0])
    with pytest.raises(InputError, match="n = 1"):
        cantilever(design, [0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 0, 0], n=1)
