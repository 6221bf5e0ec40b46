import numpy as np
import pytest
from hypothesis import given, settings
from scipy.spatial.transform import Rotation

from pmstiff import Design
from pmstiff.machines.upr_pru.beam_compliance import (
    beam_compliance,
    limb_beam_compliance,
    limb_compliance,
    paper_limb_compliance,
)
from pmstiff.machines.upr_pru.kinematics import assemble
from pmstiff.machines.upr_pru.screws import analytic_wrenches
from tests.support import reachable_pose


def strain_energy(design, A, B, origin, w, n=64):
    """U of a uniform beam B→A under wrench w at origin, by Gauss–Legendre quadrature
    of the internal forces of each section (independent of the closed form)."""
    axis = A - B
    L = np.linalg.norm(axis)
    s = axis / L
    x, wt = np.polynomial.legendre.leggauss(n)
    v, wt = (x + 1) * L / 2, wt * L / 2
    f, m = w[:3], w[3:]
    EA, GAs = design.E * design.area, design.G * design.k_shear * design.area
    EI, GJ = design.E * design.inertia, design.G * design.polar_inertia
    U = 0.0
    for vk, wk in zip(v, wt):
        X = A - vk * s
        mx = m + np.cross(origin - X, f)
        fa, ma = f @ s, mx @ s
        U += wk * (fa**2 / EA + (f @ f - fa**2) / GAs + (mx @ mx - ma**2) / EI + ma**2 / GJ) / 2
    return U


def test_cantilever_textbook_and_finite_differences():
    d = Design(d=0.03)
    L = 0.8
    A, B = np.array([0, 0, L]), np.zeros(3)
    C = beam_compliance(d, A, B, A)                     # wrench at the free end
    EI, GAs = d.E * d.inertia, d.G * d.k_shear * d.area
    # Timoshenko tip compliance of a clamped-free beam.
    assert C[0, 0] == pytest.approx(L**3 / (3 * EI) + L / GAs, rel=1e-13)
    assert C[1, 1] == pytest.approx(C[0, 0], rel=1e-13)
    assert C[2, 2] == pytest.approx(L / (d.E * d.area), rel=1e-13)
    assert C[3, 3] == pytest.approx(L / EI, rel=1e-13)
    assert C[5, 5] == pytest.approx(L / (d.G * d.polar_inertia), rel=1e-13)
    assert abs(C[0, 4]) == pytest.approx(L**2 / (2 * EI), rel=1e-13)
    # Hessian of the quadrature energy by central differences.
    scale = np.array([1e3, 1e3, 1e3, 1e2, 1e2, 1e2])
    H = np.empty((6, 6))
    for i in range(6):
        for j in range(6):
            ei, ej = np.eye(6)[i] * scale[i], np.eye(6)[j] * scale[j]
            H[i, j] = (strain_energy(d, A, B, A, ei + ej) - strain_energy(d, A, B, A, ei - ej)
                       - strain_energy(d, A, B, A, ej - ei) + strain_energy(d, A, B, A, -ei - ej)) \
                / (4 * scale[i] * scale[j])
    assert np.abs(H - C).max() < 1e-9 * np.abs(C).max()


def test_energy_at_an_offset_origin():
    rng = np.random.default_rng(3)
    d = Design()
    for _ in range(5):
        A, B, o = rng.normal(size=(3, 3))
        w = rng.normal(size=6) * [100, 100, 100, 10, 10, 10]
        C = beam_compliance(d, A, B, o)
        assert w @ C @ w / 2 == pytest.approx(strain_energy(d, A, B, o, w), rel=1e-12)


def test_rigid_transform_covariance():
    rng = np.random.default_rng(4)
    d = Design()
    A, B, o = rng.normal(size=(3, 3))
    Q = Rotation.random(random_state=5).as_matrix()
    t = rng.normal(size=3)
    C = beam_compliance(d, A, B, o)
    C2 = beam_compliance(d, Q @ A + t, Q @ B + t, Q @ o + t)
    T = np.kron(np.eye(2), Q)
    assert np.abs(C2 - T @ C @ T.T).max() < 1e-12 * np.abs(C).max()
    assert np.abs(C - C.T).max() == 0 and np.linalg.eigvalsh(C).min() > 0


@settings(max_examples=200, deadline=None)
@given(reachable_pose())
def test_paper_eqs_11_16_equal_wt_cbeam_w(pose):
    d = Design()
    a = assemble(d, *pose)
    CL = limb_compliance(limb_beam_compliance(d, a), analytic_wrenches(a))
    CP = paper_limb_compliance(d, a)
    assert np.abs(CL - CP).max() < 1e-12 * np.abs(CP).max()
    assert np.linalg.eigvalsh(CP).min() > 0


def test_paper_forms_in_other_designs():
    d = Design(l1=0.2, l2=0.3, l3=0.15, l4=0.3, l=0.6, d=0.03, shear_coefficient=0.75)
    a = assemble(d, np.linspace(0.4, 0.6, 4), 0.2, -0.3)
    CL = limb_compliance(limb_beam_compliance(d, a), analytic_wrenches(a))
    assert np.abs(CL - paper_limb_compliance(d, a)).max() < 1e-12 * np.abs(CL).max()
