"""The 2UPR–2PRU's limb links as the generic core draws them (:func:`pmstiff.core.elasticity.elastic.member_field`,
the member wrenches of :meth:`pmstiff.Mechanism.solve`) against closed forms: textbook cantilevers,
the paper's strain-energy compliance (compliance.py) and the screw model's limb shares (Eq. 21)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pmstiff import InputError
from pmstiff.core.elasticity.elastic import Material, make_section, member_field, section_frame
from pmstiff.machines.upr_pru.beam_compliance import beam_compliance
from pmstiff.machines.upr_pru.stiffness import deformation, evaluate
from tests.support.beams import limb_shares, wrench_at
from tests.support.viewer import CASE3, POSE3


def _link_field(design, B, A, force, moment, n: int = 30):
    """member_field of the design's solid round link clamped at B, loaded at A: (x, points, u, theta)."""
    mat = Material.from_moduli("steel", design.E, G=design.G)
    sec = make_section({"shape": "solid_circle", "d": design.d, "shear_coefficient": design.k_shear}, "d")
    B, A = np.asarray(B, float), np.asarray(A, float)
    frame = section_frame(B, A, [0.3, 0.5, 0.8]) if np.linalg.norm(A - B) > 0 else np.eye(3)   # round: any axes
    return member_field(B, A, frame, [(None, sec)], mat, force, moment, n)


# -- the link's deflected shape -------------------------------------------------------------------
def test_link_tip_force_closed_form(design):
    L, P = 0.67, 250.0
    EI, kGA = design.E * design.inertia, design.G * design.k_shear * design.area
    x, X, u, th = _link_field(design, [0, 0, 0], [0, 0, L], [P, 0, 0], [0, 0, 0], n=31)
    assert u[-1, 0] == pytest.approx(P * L**3 / (3 * EI) + P * L / kGA, rel=1e-12)
    assert th[-1, 1] == pytest.approx(P * L**2 / (2 * EI), rel=1e-12)        # end slope
    np.testing.assert_allclose(u[:, 0], P * (L * x**2 / 2 - x**3 / 6) / EI + P * x / kGA, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(u[:, 1:], 0.0, atol=1e-12 * np.abs(u).max())      # round-off of the axes
    assert u[-1, 0] == pytest.approx(3.902e-4, rel=1e-3)  # by hand: 389.0 µm bending + 1.2 µm shear
    np.testing.assert_allclose(X[[0, -1]], [[0, 0, 0], [0, 0, L]], atol=1e-15)


def test_link_tip_moment_axial_and_torsion(design):
    L, Mo, N, T = 0.5, 40.0, 1e4, 30.0
    EI, EA, GJ = design.E * design.inertia, design.E * design.area, design.G * design.polar_inertia
    _, _, u, th = _link_field(design, [0.1, 0.2, 0.0], [0.1, 0.2 + L, 0.0], [0, N, 0], [Mo, T, 0])
    # A moment about +x turns the +y beam's tip towards +z: u = M×s·L²/2EI, θ = M·L/EI.
    np.testing.assert_allclose(u[-1], [0.0, N * L / EA, Mo * L**2 / (2 * EI)], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(th[-1], [Mo * L / EI, T * L / GJ, 0.0], rtol=1e-12, atol=1e-18)


def test_link_tip_agrees_with_strain_energy_compliance(design):
    """Tip displacement and rotation = C_beam·w (compliance.py, the Hessian of the energy)."""
    rng = np.random.default_rng(7)
    for _ in range(5):
        B = rng.normal(size=3)
        A, o, w = B + 0.5 * rng.normal(size=3), B + rng.normal(size=3), 200 * rng.normal(size=6)
        twist = beam_compliance(design, A, B, o) @ w                   # at o, base axes
        fm = wrench_at(w, o, A)
        _, _, u, th = _link_field(design, B, A, fm[:3], fm[3:])
        np.testing.assert_allclose(u[-1], twist[:3] + np.cross(twist[3:], A - o), rtol=1e-10)
        np.testing.assert_allclose(th[-1], twist[3:], rtol=1e-10)


def test_link_field_rejects_bad_input(design):
    with pytest.raises(InputError, match="coincide"):
        _link_field(design, [0, 0, 1], [0, 0, 1], [1, 0, 0], [0, 0, 0])
    with pytest.raises(InputError, match="n = 1"):
        _link_field(design, [0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 0, 0], n=1)


# -- the wrench each limb carries -----------------------------------------------------------------
@pytest.mark.parametrize("pose, wrench", [(POSE3, CASE3["wrench"]),
                                          ((0.70, -0.4, 0.2), [300.0, -50.0, 20.0, 0.0, 5.0, -7.0])])
def test_member_wrenches_are_the_limb_shares(pose, wrench):
    """The mechanism's member wrenches (at A_i) are the closed-form shares W_L·C_L⁻¹·W_Lᵀ·D_M of the
    paper's model moved to A_i; at o they sum to the external wrench (K_M·D_M = W_M)."""
    from pmstiff.machines.upr_pru.model import Manipulator
    from pmstiff.machines.upr_pru.task import task_of
    manip = Manipulator()
    mech, w = manip.mechanism, np.asarray(wrench, float)
    q = mech.assemble(task=task_of(*pose))
    sol = mech.solve(q, w)
    s, D = evaluate(manip.design, *pose), deformation(manip.design, *pose, w)
    shares = limb_shares(s.W_L, s.C_L, D)
    A, _, o = manip.link_endpoints(*pose)
    data = mech.model.createData()
    pin.framesForwardKinematics(mech.model, data, q)
    at_o = []
    for k, mem in enumerate(mech.members):                       # upr1, upr2, pru3, pru4
        b = data.oMf[mech.frame_id(mem.to_frame)].translation
        np.testing.assert_allclose(b, A[k], atol=1e-12)
        carried = np.asarray(sol.member_wrenches[mem.name], float)
        ref = wrench_at(shares[k], o, A[k])
        np.testing.assert_allclose(carried, ref, rtol=0, atol=1e-9 * np.abs(ref).max())
        at_o.append(wrench_at(carried, b, o))
    np.testing.assert_allclose(np.sum(at_o, 0), w, rtol=0, atol=1e-9 * np.abs(w).max())
    assert np.abs(shares).max() > 100.0            # overconstrained: limbs carry more than W_M
