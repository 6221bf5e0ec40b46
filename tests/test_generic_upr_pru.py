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
    M = mech.placement("platform", q)
    np.testing.assert_allclose(M.translation, platform_centre(0.55, -0.3), atol=1e-14)
    np.testing.assert_allclose(M.rotation, rotation(-0.3, 0.25), atol=1e-14)
