"""The paper's 2UPR–2PRU through the generic engine (pmstiff.Mechanism) against its closed forms."""

from __future__ import annotations

import numpy as np
import pytest

import pmstiff
from pmstiff.machines.upr_pru.kinematics import random_reachable_poses


@pytest.fixture(scope="module")
def manip():
    return pmstiff.Manipulator()


@pytest.fixture(scope="module")
def mech(manip):
    return manip.mechanism


def test_loads_checked_in_files_by_yaml_alone():
    m = pmstiff.Mechanism.load("urdf/2upr2pru.closures.yaml")
    assert m.actuators == ("upr1_p", "upr2_p", "pru3_p", "pru4_p")
    assert m.task_coordinates == ("z", "ry", "rx")
    assert [c.kind for c in m.closures] == ["6d"] * 3
    assert [mb.name for mb in m.members] == ["upr1", "upr2", "pru3", "pru4"]
    assert m.model.nq == 16


def test_mobility_free_three_locked_zero(mech, manip):
    q = manip.configuration(0.6, 0.2, -0.15)
    mob = mech.mobility(q)
    assert (mob.free, mob.locked) == (3, 0)


def test_assemble_from_actuators_reproduces_closed_form(mech, manip, design):
    z, b, g = random_reachable_poses(design, 6, seed=3)
    for pose in zip(z, b, g):
        q_cf = manip.configuration(*pose)
        qa = manip.inverse_kinematics(*pose)
        np.testing.assert_allclose(mech.actuator_values(q_cf), qa, rtol=0, atol=1e-15)
        q = mech.assemble(actuators=qa)
        assert mech.closure_residual(q) < 1e-12
        np.testing.assert_allclose(q, q_cf, rtol=0, atol=1e-9)


def test_assemble_from_task_reproduces_closed_form(mech, manip, design):
    z, b, g = random_reachable_poses(design, 6, seed=4)
    for pose in zip(z, b, g):
        q = mech.assemble(task={"z": pose[0], "ry": pose[1], "rx": pose[2]})
        np.testing.assert_allclose(q, manip.configuration(*pose), rtol=0, atol=1e-9)
        values = mech.task_values(q)
        np.testing.assert_allclose([values["z"], values["ry"], values["rx"]], pose, rtol=0, atol=1e-12)


def test_inconsistent_actuators_do_not_converge(mech, manip):
    qa = manip.inverse_kinematics(0.6, 0.1, 0.1) + np.array([0.0, 0.0, 0.0, 0.02])
    with pytest.raises(pmstiff.ConvergenceError, match="did not converge"):
        mech.assemble(actuators=qa)


def test_placement_matches_closed_form_platform(mech, manip):
    from pmstiff.machines.upr_pru.kinematics import platform_centre, rotation
    q = manip.configuration(0.55, -0.3, 0.25)
    M = mech.placement(q, "platform")
    np.testing.assert_allclose(M.translation, platform_centre(0.55, -0.3), atol=1e-14)
    np.testing.assert_allclose(M.rotation, rotation(-0.3, 0.25), atol=1e-14)


def _random_designs(n: int, seed: int):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        l1, l3 = rng.uniform(0.15, 0.3), rng.uniform(0.12, 0.25)
        l2, l4 = rng.uniform(0.3, 0.5), rng.uniform(l3 + 0.05, l3 + 0.2)
        d = pmstiff.Design(l1=l1, l2=l2, l3=l3, l4=l4, l=rng.uniform(0.55, 0.8), d=rng.uniform(0.03, 0.07),
                           nu=rng.uniform(0.25, 0.35), G=rng.uniform(70e9, 85e9),
                           z_range=(0.5, 0.7), name="random")
        try:
            random_reachable_poses(d, 10, seed=1)
        except pmstiff.PmStiffError:
            continue
        out.append(d)
    return out


def _check_against_closed_form(manip, count: int, seed: int, tol: float = 1e-9):
    from pmstiff.machines.upr_pru import stiffness as closed
    z, b, g = random_reachable_poses(manip.design, count, seed=seed, margin=1e-3)
    qs = manip.configuration(z, b, g)
    K_ref = closed.evaluate(manip.design, z, b, g, method="analytic").K_M
    for method in ("limbs", "energy"):
        K = manip.mechanism.stiffness(qs, method=method)
        err = np.abs(K - K_ref).max((-1, -2)) / np.abs(K_ref).max((-1, -2))
        assert err.max() < tol, (method, float(err.max()))


def test_generic_stiffness_equals_paper_closed_form_table1(manip):
    _check_against_closed_form(manip, 200, seed=11)


def test_generic_stiffness_equals_paper_closed_form_random_designs():
    for k, design in enumerate(_random_designs(4, seed=7)):
        _check_against_closed_form(pmstiff.Manipulator(design), 50, seed=k)


def test_screw_view_limbs_match_paper_wrench_spaces(mech, manip):
    from pmstiff.machines.upr_pru import stiffness as closed
    q = manip.configuration(0.62, -0.25, 0.3)
    limbs = mech.limb_wrenches(q)
    assert [lw.name for lw in limbs] == ["platform", "upr2_tip", "pru3_tip", "pru4_tip"]
    K = sum(lw.W @ np.linalg.inv(lw.C) @ lw.W.T for lw in limbs)
    K_ref = closed.evaluate(manip.design, 0.62, -0.25, 0.3).K_M
    np.testing.assert_allclose(K, K_ref, rtol=0, atol=1e-10 * np.abs(K_ref).max())
    # Each limb transmits 3 wrenches (paper Section 3): W is reciprocal to the limb's passive twists.
    J = manip.limb_jacobians(0.62, -0.25, 0.3)
    for k, lw in enumerate(limbs):
        joints = manip.joints_of(("upr1", "upr2", "pru3", "pru4")[k])
        passive = [c for c, name in enumerate(joints) if not name.endswith("_p")]
        assert lw.W.shape == (6, 3)
        assert np.abs(lw.W.T @ J[k][:, passive]).max() < 1e-12


def test_generic_deformation_and_kappa_equal_closed_form(mech, manip):
    from pmstiff.machines.upr_pru import stiffness as closed
    z, b, g = random_reachable_poses(manip.design, 20, seed=5, margin=1e-3)
    w = np.array([100.0, -50.0, 800.0, 10.0, -20.0, 5.0])
    qs = manip.configuration(z, b, g)
    D_ref = closed.deformation(manip.design, z, b, g, w)
    np.testing.assert_allclose(mech.deformation(qs, w), D_ref, rtol=1e-9, atol=1e-9 * np.abs(D_ref).max())
    np.testing.assert_allclose(mech.stiffness_index(qs, w), closed.stiffness_index(manip.design, z, b, g, w), rtol=1e-9)
