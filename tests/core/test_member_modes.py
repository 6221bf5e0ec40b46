"""Modes with the members' own mass along them (`Mechanism.modes(..., elements=n)`): the tree's mass against
Pinocchio, a clamped–pinned tube against the Timoshenko and Euler–Bernoulli closed forms, massless members
against the light-member model, the default's choice, the energy shares, the count and option errors."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

import pmstiff
from pmstiff import gallery
from pmstiff.core.modes.member_modes import MemberModal
from pmstiff.core.modes.natural import mode_motion
from pmstiff.errors import InputError, PmStiffWarning
from tests.support.beams import timoshenko_clamped_pinned
from tests.support.heavy import clamped_pinned_tube, tube_rps
from tests.support.machines import ups6

BETA_L = np.array([3.9266023, 7.0685827, 10.2101761])      # clamped–pinned Euler–Bernoulli beam, (βL)


@pytest.mark.parametrize("name", ["3-rps", "delta", "exechon"])
def test_tree_mass_and_jacobians_are_pinocchios(name):
    # The augmented tree's joint-space inertia (members' pieces on it) and platform Jacobian, computed
    # without a pin.Data of that tree, against Pinocchio's crba and frame Jacobian on it.
    m = gallery.build(name)
    mm = MemberModal(m, m.home, 2)
    data = mm.model.createData()
    qa = mm.tree.lift(m.home)
    M = pin.crba(mm.model, data, qa)
    M = np.triu(M) + np.triu(M, 1).T
    pin.computeJointJacobians(mm.model, data, qa)
    pin.updateFramePlacements(mm.model, data)
    J = pin.getFrameJacobian(mm.model, data, mm.platform, pin.LOCAL_WORLD_ALIGNED)
    assert np.abs(mm.M - M).max() <= 1e-13 * np.abs(M).max()
    assert np.abs(mm.Jo - J).max() <= 1e-13 * np.abs(J).max()


def test_clamped_pinned_tube_is_the_timoshenko_beam():
    # One steel tube, clamped at the base, pinned at its tip: its bending pairs against the exact Timoshenko
    # frequency equation (the engine's shear coefficient, rotary inertia ρI) within 0.5 % with 32 springs,
    # converging as 1/n²; the first one against Euler–Bernoulli too; the torsion mode (tip free to turn
    # about the axis) against π/(2L)·√(G/ρ).
    L = 1.5
    m = clamped_pinned_tube(L)
    sec, mat = m.members[0].segments[0][1], m.members[0].material
    timo = timoshenko_clamped_pinned(mat.E, mat.G, sec.shear_coefficients(mat.nu)[0], mat.density, sec.A, sec.Iy,
                                     L, 3)
    # the reference itself: without shear and rotary inertia it is Euler–Bernoulli's (βL)²·√(EI/ρAL⁴)
    eb = BETA_L**2 * np.sqrt(mat.E * sec.Iy / (mat.density * sec.A * L**4)) / (2 * np.pi)
    assert np.allclose(timoshenko_clamped_pinned(mat.E, 1e8 * mat.G, 1.0, mat.density, sec.A, sec.Iy, L, 3,
                                                 rotary=False), eb, rtol=1e-7)
    modes = m.modes(m.home, 7, elements=32)
    f = modes.frequencies
    assert np.allclose(f[:6:2], f[1:6:2], rtol=1e-9)                      # a round tube: pairs
    assert np.abs(f[:6:2] / timo - 1).max() <= 0.005
    assert abs(f[0] / eb[0] - 1) <= 0.005
    assert f[6] == pytest.approx(np.pi / (2 * L) * np.sqrt(mat.G / mat.density) / (2 * np.pi), rel=1e-3)
    with pytest.warns(PmStiffWarning, match="elements=16"):
        coarse = m.modes(m.home, 6, elements=16).frequencies
    ratio = (coarse[:6:2] - timo) / (f[:6:2] - timo)
    assert np.all((3.5 < ratio) & (ratio < 4.5))                          # second order in 1/n
    assert modes.member == ("tube",) * 7 and np.all(modes.platform_share == 0) and modes.elements == 32
    assert np.all(modes.error < 0.005) and modes.modal_masses is None    # the tip is held: no K_M


def _bodies_no_density(leg_bodies: bool):
    # The test 6-UPS with flexible legs, a platform with inertia (and leg bodies), members without density.
    u, y, _ = ups6()
    for i in range(6 if leg_bodies else 0):
        u = u.replace(f'<link name="leg{i}_cyl"/>',
                      f'<link name="leg{i}_cyl"><inertial><origin xyz="0 0 0.2"/><mass value="{2.0 + 0.1 * i!r}"/>'
                      '<inertia ixx="0.03" iyy="0.03" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>')
    u = u.replace('<link name="platform"/>',
                  '<link name="platform"><inertial><origin xyz="0.03 -0.02 0.05"/><mass value="20.0"/>'
                  '<inertia ixx="0.5" iyy="0.6" izz="0.9" ixy="0.05" ixz="0" iyz="0.02"/></inertial></link>')
    return pmstiff.Mechanism.from_texts(u, y)


@pytest.mark.parametrize("leg_bodies", [False, True])
def test_without_member_mass_springs_in_a_row_are_the_light_model(leg_bodies):
    # Massless members: n springs in a row condense to the member's compliance, the bodies sit where they
    # did, so the modes are the light-member model's (a second computation of everything but the lumping).
    m = _bodies_no_density(leg_bodies)
    q = m.home
    count = 8 if leg_bodies else 6
    light, rows = m.modes(q, count, elements=0), m.modes(q, count, elements=3)
    assert np.abs(rows.frequencies / light.frequencies - 1).max() <= 1e-9
    assert np.abs(rows.modal_masses.sum(0) - light.modal_masses.sum(0)).max() <= 1e-8 * light.modal_masses.max()
    assert rows.error.max() <= 1e-9 and rows.member == (None,) * count
    if not leg_bodies:                                   # distinct frequencies: the same shapes, the platform alone
        assert np.all(np.diff(light.frequencies) > 1e-3 * light.frequencies[1:])
        assert np.abs(rows.shapes - light.shapes).max() <= 1e-7 * np.abs(light.shapes).max()
        assert np.allclose(rows.platform_share, 1.0, rtol=1e-12) and np.allclose(light.platform_share, 1.0, rtol=1e-12)
        assert np.abs(rows.dq - light.dq).max() <= 1e-7 * np.abs(light.dq).max()


def test_light_members_by_default_are_todays_model():
    # Members under 2 % of the moving mass: the default is the light-member model, bit for bit, and gives
    # what it gave before springs in a row existed (the numbers of that code).
    from tests.fea.test_modes import _massive
    m, _, _ = _massive("3-rps")
    assert m.modal_model.heaviest_member(m.home)[1] < 0.02
    modes = m.modes(m.home)
    np.testing.assert_array_equal(modes.frequencies, m.modes(m.home, elements=0).frequencies)
    before = [2.0769331644621603, 2.082284203029738, 5.106001385154688, 86.07399071160187, 138.1102455416511,
              152.0822422359803]
    assert np.abs(modes.frequencies / before - 1).max() <= 1e-12 and modes.elements == 0 and modes.error is None


def test_heavy_members_refine_by_default():
    # Legs at 16 % of the platform (4.5 % of the moving mass): springs in a row, refined until the six lowest
    # change by less than 0.5 % from n to 2n; they are the three platform sways and spin and three leg modes.
    m = tube_rps()
    modes = m.modes(m.home)
    assert modes.elements == 16 and modes.error.max() <= 0.005
    check = m.modes(m.home, 6, elements=8).frequencies
    assert np.allclose(modes.error, np.abs(check / modes.frequencies - 1), rtol=1e-9)
    assert modes.member[:3] == (None,) * 3 and set(modes.member[3:]) <= {"leg1", "leg2", "leg3"}
    assert np.all(modes.platform_share[:3] > 0.9) and np.all(modes.platform_share[3:] < 0.1)
    # the kinetic energy is all on the platform and the legs (no other body has mass here)
    mm = MemberModal(m, m.home, 4)
    _, X, _, _ = mm.solve(9)
    platform, members = mm.shares(X)
    assert np.allclose(platform + sum(members.values()), 1.0, rtol=1e-12)


def test_count_beyond_the_modes_with_mass_is_refused():
    # Issue 24 3.7: the light-member 6-UPS has six modes with mass; a seventh was a 3.2e7 Hz artefact with
    # NaN shapes. With its legs' mass along them it has their own modes (its legs bend at 10 Hz).
    m = gallery.build("6-ups")
    q = m.home
    with pytest.raises(InputError, match=r"count = 7: .* has 6 mode\(s\) with mass"):
        m.modes(q, 7, elements=0)
    six = m.modes(q, 6, elements=0)
    assert np.isfinite(six.shapes).all() and six.frequencies.max() < 200
    seven = m.modes(q, 7)
    assert np.isfinite(seven.shapes).all() and seven.frequencies.max() < 11 and all(seven.member)
    with pytest.raises(InputError, match=r"count = 1000: .* has \d+ mode\(s\) with mass .* 1 spring"):
        m.modes(q, 1000)


def test_explicit_elements_warn_when_far_from_twice_as_many():
    m = tube_rps()
    with pytest.warns(PmStiffWarning, match="elements=1: the frequencies change by up to"):
        coarse = m.modes(m.home, 6, elements=1)
    assert coarse.elements == 1 and coarse.error.max() > 0.005
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fine = m.modes(m.home, 3, elements=4)
    assert fine.error.max() <= 0.005


def test_bad_elements():
    m = tube_rps()
    for bad in (-1, 33, 2.5, True, "4"):
        with pytest.raises(InputError, match="elements"):
            m.modes(m.home, 3, elements=bad)
    with pytest.raises(TypeError):
        m.modes(m.home, 3, 4)                       # keyword-only


def test_mode_motion_with_springs_in_a_row():
    # The light model's ½·θᵀ·C⁻¹·θ is the mode's ω²/2, and one spring per member is that same model
    # for the stiffness; with more, the members' twists sum their pieces' and the platform moves as the mode.
    from tests.support.viewer import _frame_motion
    m = tube_rps()
    q = m.home
    for elements in (0, 1, 8):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PmStiffWarning)      # elements=1 is far from 2
            modes = m.modes(q, 4, elements=elements)
        for k in range(4):
            sol = mode_motion(m, q, modes, k)
            assert 2 * sol.energy == pytest.approx((2 * np.pi * modes.frequencies[k]) ** 2, rel=1e-9)
            v = _frame_motion(m, q, sol, m.platform_frame)
            assert np.abs(v - modes.shapes[k][:3]).max() <= 1e-9 * max(np.abs(modes.dq[k]).max(), 1e-300)


def test_member_count_message_names_the_number():
    m = tube_rps()
    with pytest.raises(InputError) as info:
        m.modes(m.home, 500, elements=2)
    n = int(re.search(r"has (\d+) mode", str(info.value)).group(1))
    with pytest.warns(PmStiffWarning):                   # the highest of a coarse model are far from converged
        modes = m.modes(m.home, n, elements=2)
    assert len(modes.frequencies) == n and np.isfinite(modes.shapes).all() and np.all(np.diff(modes.frequencies) >= 0)
