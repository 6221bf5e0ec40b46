"""Wrenches: the paper's unit screws against Pinocchio's joint twists, both routes to K_M."""

import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from scipy.linalg import subspace_angles

from pmstiff import Design, InputError, Manipulator
from pmstiff.core.spatial.screws import line_wrench, reciprocal_wrenches
from pmstiff.machines.upr_pru.kinematics import assemble
from pmstiff.machines.upr_pru.screws import analytic_wrenches
from pmstiff.machines.upr_pru.stiffness import evaluate
from tests.support import reachable_pose

ROBOT = Manipulator()
ACTUATED = (2, 2, 0, 0)               # column of the P joint in each limb's twist matrix


@settings(max_examples=150, deadline=None)
@given(reachable_pose())
def test_pinocchio_wrench_spans_equal_the_paper_screws(pose):
    a = assemble(ROBOT.design, *pose)
    W_paper = analytic_wrenches(a)
    J = ROBOT.limb_jacobians(*pose)
    res = evaluate(ROBOT.design, *pose, method="pinocchio")
    for i in range(4):
        scale = np.linalg.norm(J[i]) * np.linalg.norm(W_paper[i])
        # Constraint wrenches are reciprocal to every joint twist of the limb.
        assert np.abs(W_paper[i][:, 1:].T @ J[i]).max() < 1e-12 * scale
        # The actuation force is reciprocal to the passive twists, not to the P joint.
        passive = np.delete(J[i], ACTUATED[i], axis=1)
        assert np.abs(W_paper[i][:, 0] @ passive).max() < 1e-12 * scale
        # s·e_z for a PRU limb: at least sqrt(1e-4) away from the singularity (strategy margin).
        assert abs(W_paper[i][:, 0] @ J[i][:, ACTUATED[i]]) > 0.005
        assert subspace_angles(W_paper[i], res.W_L[i]).max() < 1e-9
        assert subspace_angles(W_paper[i][:, 1:], reciprocal_wrenches(J[i])).max() < 1e-9


@settings(max_examples=100, deadline=None)
@given(reachable_pose())
def test_both_methods_give_the_same_stiffness(pose):
    Ka = evaluate(ROBOT.design, *pose, method="analytic").K_M
    Kp = evaluate(ROBOT.design, *pose, method="pinocchio").K_M
    assert np.abs(Kp - Ka).max() < 1e-9 * np.abs(Ka).max()
    assert np.abs(Kp - Kp.T).max() == 0 and np.linalg.eigvalsh(Kp).min() > 0


@pytest.mark.filterwarnings("ignore::pmstiff.errors.PmStiffWarning")  # poses past z_range on purpose
def test_both_methods_on_another_design_batch():
    d = Design(l1=0.2, l2=0.3, l3=0.15, l4=0.3, l=0.6, d=0.03)
    z, b, g = np.array([0.4, 0.5, 0.55]), np.array([0.2, -0.3, 0.0]), np.array([-0.1, 0.4, 0.0])
    Ka = evaluate(d, z, b, g).K_M
    Kp = evaluate(d, z, b, g, method="pinocchio").K_M
    assert np.abs(Kp - Ka).max() < 1e-9 * np.abs(Ka).max()


def test_line_wrench_moment_and_order():
    w = line_wrench([0, 0, 1.0], [1.0, 0, 0], [0, 0, 0])
    assert w.tolist() == [0, 0, 1, 0, -1, 0]            # linear first; r × f = x × z = −y
    # Reciprocal product with a twist: a pure rotation about z through the origin
    # does no work against a force along z.
    assert w @ np.array([0, 0, 0, 0, 0, 1.0]) == 0


def ur5():
    share = Path(importlib.metadata.distribution("example-robot-data").locate_file("cmeel.prefix/share"))
    path = share / "example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
    return pin.buildModelFromUrdf(str(path))


def test_reciprocal_wrenches_on_a_known_serial_robot():
    model = ur5()
    data = model.createData()
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    J = pin.getFrameJacobian(model, data, model.getFrameId("tool0"), pin.LOCAL_WORLD_ALIGNED)
    assert J.shape == (6, 6)
    assert reciprocal_wrenches(J).shape == (6, 0)            # a full-rank arm transmits nothing
    for keep in ([0, 1, 2, 3], [1, 2, 4], [0, 5]):
        W = reciprocal_wrenches(J[:, keep])
        assert W.shape == (6, 6 - len(keep))
        assert np.abs(W.T @ J[:, keep]).max() < 1e-12
        assert np.allclose(W.T @ W, np.eye(W.shape[1]), atol=1e-12)
        removed = [k for k in range(6) if k not in keep]
        assert np.linalg.matrix_rank(W.T @ J[:, removed]) == len(removed)
    with pytest.raises(InputError, match=r"\(6, k\)"):
        reciprocal_wrenches(J[:3])
