"""The Pinocchio model against the closed forms, finite differences and itself."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings

from pmstiff.errors import ConvergenceError, InputError, UnreachablePoseError
from pmstiff.machines.upr_pru.design import Design
from pmstiff.machines.upr_pru.kinematics import LIMBS, assemble, random_reachable_poses, rotation
from pmstiff.machines.upr_pru.model import URDF_DIR, Manipulator, load
from tests.support import reachable_pose

TABLE1, PROTOTYPE = Design(), Design.prototype()


@pytest.fixture(scope="module")
def robot():
    return Manipulator()


@pytest.fixture(scope="module")
def proto():
    return Manipulator(PROTOTYPE)


_SETTINGS = settings(max_examples=200, deadline=None,
                     suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.filter_too_much])


@_SETTINGS
@given(pose=reachable_pose(margin=0.0))
def test_closed_form_configuration_closes_every_loop(robot, pose):
    z, beta, gamma = pose
    assert robot.closure_residual(z, beta, gamma) < 1e-10
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.configuration(z, beta, gamma))
    o, R = np.array([z * np.tan(beta), 0.0, z]), rotation(beta, gamma)
    for name in robot.tip_frames + (robot.platform_frame,):
        M = data.oMf[robot.model.getFrameId(name)]
        np.testing.assert_allclose(M.translation, o, atol=1e-12)
        np.testing.assert_allclose(M.rotation, R, atol=1e-12)
    # the 6D closure models agree: c1Mc2 is the identity
    for cm in robot.constraint_models:
        cd = cm.createData()
        cm.calc(robot.model, data, cd)
        assert np.linalg.norm(pin.log6(cd.c1Mc2).vector) < 1e-10


@_SETTINGS
@given(pose=reachable_pose(margin=0.0))
def test_link_endpoints_equal_closed_form(robot, pose):
    z, beta, gamma = pose
    asm = assemble(TABLE1, z, beta, gamma)
    A, B, o = robot.link_endpoints(z, beta, gamma)
    np.testing.assert_allclose(A, asm.A, atol=1e-12)
    np.testing.assert_allclose(B, asm.B, atol=1e-12)
    np.testing.assert_allclose(o, asm.p, atol=1e-12)
    lengths = np.linalg.norm(A - B, axis=-1)
    q = robot.inverse_kinematics(z, beta, gamma)
    np.testing.assert_allclose(lengths, [q[0], q[1], TABLE1.l, TABLE1.l], atol=1e-12)


def test_batch_equals_scalar(robot):
    z, beta, gamma = (v.reshape(2, 3) for v in random_reachable_poses(TABLE1, 6, seed=1))
    residual = robot.closure_residual(z, beta, gamma)
    J = robot.limb_jacobians(z, beta, gamma)
    A, B, o = robot.link_endpoints(z, beta, gamma)
    q = robot.configuration(z, beta, gamma)
    assert residual.shape == (2, 3) and J.shape == (2, 3, 4, 6, 4) and q.shape == (2, 3, 16)
    assert A.shape == B.shape == (2, 3, 4, 3) and o.shape == (2, 3, 3)
    for idx in np.ndindex(2, 3):
        args = z[idx], beta[idx], gamma[idx]
        assert isinstance(robot.closure_residual(*args), float)
        assert robot.closure_residual(*args) == residual[idx]
        np.testing.assert_array_equal(robot.limb_jacobians(*args), J[idx])
        np.testing.assert_array_equal(robot.configuration(*args), q[idx])
        np.testing.assert_array_equal(robot.link_endpoints(*args)[0], A[idx])


def test_configuration_places_joints_by_name(robot):
    z, beta, gamma = 0.6, 0.2, -0.3
    q, joints = robot.configuration(z, beta, gamma), assemble(TABLE1, z, beta, gamma).joints
    for k, _limb in enumerate(LIMBS):
        for j, name in enumerate(robot.joint_names[4 * k:4 * k + 4]):
            assert q[robot.model.joints[robot.model.getJointId(name)].idx_q] == joints[k, j]
    assert robot.joint_names[4 * 2] == "pru3_p" and robot.joints_of("pru3") == robot.joint_names[8:12]


@pytest.mark.parametrize("design,seed", [(TABLE1, 2), (PROTOTYPE, 3)], ids=["table1", "prototype"])
def test_forward_kinematics_inverts_inverse_kinematics(design, seed):
    manip = Manipulator(design)
    z, beta, gamma = random_reachable_poses(design, 10, seed)
    assert len(z) == 10
    q = manip.inverse_kinematics(z, beta, gamma)
    for n in range(10):
        pose = manip.forward_kinematics(q[n])
        assert all(isinstance(v, float) for v in pose)
        np.testing.assert_allclose(pose, (z[n], beta[n], gamma[n]), atol=1e-9)
    zb, bb, gb = manip.forward_kinematics(q[:3])                      # batch in, arrays out
    np.testing.assert_allclose(np.stack([zb, bb, gb], -1), np.stack([z, beta, gamma], -1)[:3], atol=1e-9)


def test_forward_kinematics_refuses_inconsistent_actuators(robot):
    q = robot.inverse_kinematics(0.6, 0.1, 0.1)
    q[0] += 0.005                                                      # 4 actuators, 3 DOF
    with pytest.raises(ConvergenceError, match=r"residual .* > 1e-12") as info:
        robot.forward_kinematics(q)
    assert repr(float(q[0])) in str(info.value)


@pytest.mark.parametrize("bad", ["abc", [0.6, 0.6, 0.1], [0.6, 0.6, np.nan, 0.1], 0.6,
                                 [[0.6, 0.6], [0.1, 0.1]], [-0.6, 0.6, 0.1, 0.1], None])
def test_forward_kinematics_rejects_malformed_input(robot, bad):
    with pytest.raises(InputError, match="actuator values"):
        robot.forward_kinematics(bad)


def test_unreachable_pose_names_the_limb(robot):
    with pytest.raises(UnreachablePoseError, match="limb 3"):
        robot.inverse_kinematics(0.75, np.radians(40), 0.0)
    with pytest.raises(UnreachablePoseError, match="limb 4"):
        robot.configuration(0.75, -np.radians(40), 0.0)
    q = robot.inverse_kinematics(0.75, np.radians(40), 0.0, on_unreachable="nan")
    assert np.isnan(q[2]) and np.isfinite(q[[0, 1, 3]]).all()


def _tip_placement(robot, q, frame_id):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[frame_id].copy()


@pytest.mark.parametrize("pose", [(0.6, 0.2, -0.3), (0.5, -0.5, 0.6), (0.7, 0.0, 0.0)])
def test_limb_jacobians_equal_finite_differences(robot, pose):
    J = robot.limb_jacobians(*pose)
    q0 = robot.configuration(*pose)
    h = 1e-6
    for k, limb in enumerate(LIMBS):
        fid = robot.model.getFrameId(robot.tip_frames[k])
        for j, name in enumerate(robot.joints_of(limb)):
            dq = np.zeros(robot.model.nq)
            dq[robot.model.joints[robot.model.getJointId(name)].idx_q] = h
            Mp, Mm = _tip_placement(robot, q0 + dq, fid), _tip_placement(robot, q0 - dq, fid)
            v = (Mp.translation - Mm.translation) / (2 * h)          # velocity of o
            W = (Mp.rotation - Mm.rotation) / (2 * h) @ Mp.rotation.T  # [ω]x, base axes
            w = np.array([W[2, 1], W[0, 2], W[1, 0]])
            np.testing.assert_allclose(J[k, :, j], np.r_[v, w], atol=1e-6)


def test_limb_jacobian_geometry(robot):
    # Independent of Pinocchio's algebra: P columns translate along B→A, a revolute
    # column about an axis through a point c has linear part ω × (o − c).
    z, beta, gamma = 0.55, 0.3, 0.2
    asm = assemble(TABLE1, z, beta, gamma)
    J = robot.limb_jacobians(z, beta, gamma)
    s = (asm.A - asm.B) / np.linalg.norm(asm.A - asm.B, axis=-1, keepdims=True)
    for k, col in enumerate((2, 2, 0, 0)):
        expected = s[k] if k < 2 else np.array([0.0, 0.0, 1.0])
        np.testing.assert_allclose(J[k, :, col], np.r_[expected, 0, 0, 0], atol=1e-12)
    y = np.array([0.0, 1.0, 0.0])
    np.testing.assert_allclose(J[0, :, 0], np.r_[np.cross(y, asm.p - asm.B[0]), y], atol=1e-12)
    np.testing.assert_allclose(J[2, :, 1], np.r_[np.cross(y, asm.p - asm.B[2]), y], atol=1e-12)


def test_sources_and_repr(robot, proto):
    assert robot.source == str(URDF_DIR) and (URDF_DIR / "2upr2pru.urdf").is_file()
    assert proto.source == "generated"
    assert "Table 1" in repr(robot) and "nq=16" in repr(robot)
    assert robot.tip_frames == ("upr1_tip", "upr2_tip", "pru3_tip", "pru4_tip")
    assert robot.from_frames == ("upr1_B", "upr2_B", "pru3_B", "pru4_B")
    assert robot.to_frames == ("upr1_A", "upr2_A", "pru3_A", "pru4_A")
    # the prototype really is another geometry
    jid = proto.model.getJointId("upr1_u1")
    np.testing.assert_array_equal(proto.model.jointPlacements[jid].translation, (0, -PROTOTYPE.l2, 0))


def test_load_returns_consistent_pinocchio_objects():
    model, visual_model, constraint_models, actuation = load()
    assert isinstance(model, pin.Model) and isinstance(visual_model, pin.GeometryModel)
    assert (model.nq, model.nv) == (16, 16) and visual_model.ngeoms == 19
    assert len(constraint_models) == 3
    assert all(isinstance(cm, pin.RigidConstraintModel) and cm.residualSize() == 6
               and cm.type == pin.ContactType.CONTACT_6D for cm in constraint_models)
    assert [cm.name for cm in constraint_models] == ["platform-upr2_tip", "platform-pru3_tip", "platform-pru4_tip"]
    assert [model.frames[model.getFrameId("platform")].parentJoint] * 3 == [cm.joint1_id for cm in constraint_models]
    assert [model.names[cm.joint2_id] for cm in constraint_models] == ["upr2_r", "pru3_u2", "pru4_u2"]
    assert actuation.tolist() == [model.joints[model.getJointId(n)].idx_q
                                  for n in ("upr1_p", "upr2_p", "pru3_p", "pru4_p")] == [2, 6, 8, 12]
    model_p = load(PROTOTYPE)[0]
    assert model_p.jointPlacements[model_p.getJointId("pru4_p")].translation[0] == PROTOTYPE.l4


def test_load_objects_fit_the_robot_wrapper_like_example_robot_data():
    # example-robot-data 6.0.0 on PyPI ships the robot files only (no Python
    # module): build its UR5 the way its loader does, with pin.RobotWrapper.
    share = Path(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share"))
    urdf_path = share / "example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    ur5 = pin.RobotWrapper.BuildFromURDF(str(urdf_path), [str(share)])
    model, visual_model, constraint_models, actuation = load()
    assert type(model) is type(ur5.model) and type(visual_model) is type(ur5.visual_model)
    assert ur5.model.nq == 6 and ur5.visual_model.ngeoms > 0
    # our objects drive the same wrapper; its frame placement is the platform centre
    ours = pin.RobotWrapper(model, visual_model=visual_model)
    z, beta, gamma = 0.6, 0.25, -0.15
    ours.framesForwardKinematics(Manipulator().configuration(z, beta, gamma))
    M = ours.data.oMf[model.getFrameId("platform")]
    np.testing.assert_allclose(M.translation, (z * np.tan(beta), 0, z), atol=1e-12)
    np.testing.assert_allclose(M.rotation, rotation(beta, gamma), atol=1e-12)


def test_manipulator_rejects_a_non_design():
    with pytest.raises(InputError, match="expected a pmstiff.Design"):
        Manipulator({"l1": 0.25})
