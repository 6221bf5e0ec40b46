"""The compliance additions on whole machines: the 2UPR–2PRU with realistic joint and actuator
compliances (closed-form screw view, the generic engine and the FE model of the same description)
and a 6-UPS with a flexible platform (legs and platform arms in series), plus the report section
on the paper's idealisation error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pmstiff.core.elasticity.bearings import BearingPair, revolute_joint_stiffness, universal_joint_stiffness
from tests.support import require_module


# -- the 2UPR–2PRU with realistic compliances: closed-form screw view, FE, the engine --------------
@pytest.fixture(scope="module")
def manip():
    import pmstiff
    return pmstiff.Manipulator()


def test_screw_view_without_compliances_is_the_paper_model(manip):
    from pmstiff.machines.upr_pru import joint_compliance as compliant
    from pmstiff.machines.upr_pru import stiffness
    z, b, g = np.array([0.5, 0.6, 0.7]), np.array([0.3, -0.2, 0.1]), np.array([-0.25, 0.35, 0.0])
    K = compliant.stiffness(manip.design, z, b, g)
    K_ref = stiffness.evaluate(manip.design, z, b, g).K_M
    assert np.allclose(K, K_ref, rtol=1e-12, atol=1e-12 * np.abs(K_ref).max())


def test_joint_frames_are_pinocchio_placements(manip):
    import pinocchio as pin

    from pmstiff.machines.upr_pru import joint_compliance as compliant
    from pmstiff.machines.upr_pru.kinematics import assemble
    pose = (0.62, 0.31, -0.27)
    model = manip.mechanism.model
    data = model.createData()
    pin.forwardKinematics(model, data, manip.configuration(*pose))
    frames = compliant.joint_frames(assemble(manip.design, *pose))
    assert len(frames) == 16
    for name, (R, p) in frames.items():
        M = data.oMi[model.getJointId(name)]
        assert np.allclose(M.rotation, R, atol=1e-12) and np.allclose(M.translation, p, atol=1e-12), name


def test_one_u_joint_matrix_equals_its_two_revolutes_in_series(manip):
    # The cross as two bearing pairs on u1 and u2, or as one 6x6 on u2 (its first axis seen
    # from u2's frame turned by -θ2 about x): the same K_M.
    from pmstiff.machines.upr_pru import joint_compliance as compliant
    from pmstiff.machines.upr_pru.kinematics import assemble
    pose = (0.6, 0.25, 0.3)
    theta2 = float(assemble(manip.design, *pose).joints[0, 1])
    pair = BearingPair(1.5e8, 2.0e7, 0.07, "single")
    two = {"upr1_u1": revolute_joint_stiffness(pair, (0, 1, 0)).yaml_value(),
           "upr1_u2": revolute_joint_stiffness(pair, (1, 0, 0)).yaml_value()}
    a1 = (0.0, math.cos(theta2), -math.sin(theta2))
    one = {"upr1_u2": universal_joint_stiffness(pair, pair, a1, (1, 0, 0)).matrix()}
    K_two = compliant.stiffness(manip.design, *pose, joints=two)
    K_one = compliant.stiffness(manip.design, *pose, joints=one)
    assert np.allclose(K_one, K_two, rtol=1e-9, atol=1e-9 * np.abs(K_two).max())
    assert np.abs(K_two - compliant.stiffness(manip.design, *pose)).max() > 0.01 * np.abs(K_two).max()


@pytest.mark.fe
@pytest.mark.parametrize("variant", ["actuators", "both"])
def test_realistic_compliances_against_fe(manip, variant):
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]'")
    from pmstiff import fea
    from pmstiff.machines.upr_pru.catalogue import Compliances
    from pmstiff.report.idealisation import _closed_form, _stroke, compliant_mechanism
    pose, w = (0.6, 0.45, -0.3), np.array([100.0, -60.0, 250.0, 40.0, 30.0, -20.0])
    c = Compliances()
    mech, q = compliant_mechanism(manip, pose, c, joints=variant == "both", actuators=True)
    D_fe = fea.deformation(mech, q, w)
    D = np.linalg.solve(_closed_form(manip, *pose, variant, c, _stroke(manip)), w)
    D_rigid = np.linalg.solve(_closed_form(manip, *pose, "ideal", c, _stroke(manip)), w)
    assert np.abs(D_fe - D).max() <= 1e-4 * np.abs(D).max()       # measured 2e-6
    assert np.abs(D - D_rigid).max() > 0.2 * np.abs(D_rigid).max()  # the compliances matter


# -- a flexible platform: a star of beams from the centre to the S points -------------------------
def _flex_machine(arm: bool):
    from pmstiff.core.mechanism import Mechanism
    from tests.support import flex_platform as fp
    urdf, sidecar, lengths = fp.texts(arm)
    mech = Mechanism.from_texts(urdf, sidecar, source="flex6ups.yaml")
    return mech, mech.assemble(actuators=lengths), fp


@pytest.mark.fe
def test_flexible_platform_is_legs_and_arms_in_series_fe():
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]'")
    from pmstiff import fea
    out = {}
    for arm in (False, True):
        mech, q, fp = _flex_machine(arm)
        C = np.column_stack([fea.deformation(mech, q, e) for e in np.eye(6)])
        out[arm] = np.linalg.inv((C + C.T) / 2)
        ref = fp.closed_form(arm)
        assert np.allclose(out[arm], ref, rtol=0, atol=1e-5 * np.abs(ref).max())   # measured 3e-6
    # Symmetric legs: every leg sees the same series spring, so K_M scales by one factor.
    _, _, fp = _flex_machine(True)
    ratio = np.diag(fp.closed_form(True)) / np.diag(fp.closed_form(False))
    assert np.allclose(ratio, ratio[0], rtol=1e-9) and 0.1 < ratio[0] < 0.3
    assert np.linalg.eigvalsh(out[False] - out[True]).min() > 0                  # softer every way


def test_flexible_platform_engine_against_series_springs():
    K = {}
    for arm in (False, True):
        mech, q, fp = _flex_machine(arm)
        K[arm] = mech.stiffness(q)
        ref = fp.closed_form(arm)
        assert np.allclose(K[arm], ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    assert np.linalg.eigvalsh(K[False] - K[True]).min() > 0.5 * np.linalg.eigvalsh(K[False]).min()


@pytest.mark.parametrize("variant", ["actuators", "joints", "both"])
def test_realistic_compliances_engine_against_screw_view(manip, variant):
    from pmstiff.machines.upr_pru.catalogue import Compliances
    from pmstiff.report.idealisation import _closed_form, _stroke, compliant_mechanism
    c = Compliances()
    for pose in ((0.6, 0.45, -0.3), (0.7, -0.2, 0.55)):
        mech, q = compliant_mechanism(manip, pose, c, joints=variant != "actuators",
                                      actuators=variant != "joints")
        K = mech.stiffness(q)
        K_ref = _closed_form(manip, *pose, variant, c, _stroke(manip))
        assert np.linalg.norm(K - K_ref) <= 1e-9 * np.linalg.norm(K_ref)   # measured 1e-13
        assert set(mech.actuator_stiffness) == ({"upr1_p", "upr2_p", "pru3_p", "pru4_p"}
                                                if variant != "joints" else set())
        assert len(mech.joint_stiffness) == (0 if variant == "actuators" else 14)


@pytest.mark.fe
def test_idealisation_section_numbers(manip, tmp_path):
    require_module("openseespy.opensees", "pip install 'pmstiff[fea]'")
    from pmstiff import data, fea
    from pmstiff.report.idealisation import compliant_mechanism, idealisation_section
    sec = idealisation_section(tmp_path, manip, step_deg=10.0, samples=1)
    assert sec.title.startswith("The paper's idealisation error")
    assert [p.name for p in sec.files] == ["idealisation_kappa_ratio.png"] and sec.files[0].stat().st_size > 10_000
    case = data.paper_tables()["table2_cases"][2]
    pose, w = (case["z"] / 1e3, case["beta"], case["gamma"]), np.asarray(case["wrench"], float)
    # The printed D_M (everything compliant) against the FE model of the same description.
    mech, q = compliant_mechanism(manip, pose)
    D_fe = fea.deformation(mech, q, w) * np.array([1e3, 1e3, 1e3, 1, 1, 1])     # mm, rad
    rows = [line.split("|") for line in sec.lines if line.startswith(f"| {case['case']} | δ")]
    assert len(rows) == 6
    printed = np.array([float(r[-3]) for r in rows])                          # the "both" column
    assert printed == pytest.approx(D_fe, rel=1e-3)                           # 4 digits printed
    ideal = np.array([float(r[3]) for r in rows])
    assert np.all(np.abs(printed) > np.abs(ideal))          # every component grows at this pose
    assert sum(line.startswith("| ") and "[" in line for line in sec.lines) == 7   # the seven loads
