"""One convention for one pose and a batch (issue 25.2): every Mechanism method takes q (nq,) or (N, nq);
a batch gives an array with a leading N, or one record whose every field has a leading N. The batch is
held to the same method called pose by pose, and the placement to Pinocchio's frame placement."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from pmstiff import InputError, gallery
from pmstiff.core.kinematics.frames import FramePose

W = np.array([30.0, -20.0, -800.0, 4.0, -3.0, 1.0])


@pytest.fixture(scope="module")
def rps():
    m = gallery.build("3-rps")
    home = m.task_values(m.home)
    qs = m.assemble(task={c: home[c] + np.array([0.0, 0.01, -0.01]) * (1 if c == "z" else 3) for c in home})
    return m, qs


def test_placement_of_a_batch_is_pinocchios_per_row(rps):
    m, qs = rps
    batch = m.placement(qs, "platform")
    assert isinstance(batch, FramePose) and batch.translation.shape == (3, 3) and batch.rotation.shape == (3, 3, 3)
    data = m.model.createData()
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(m.model, data, q)
        M = data.oMf[m.model.getFrameId("platform")]
        one = m.placement(q, "platform")
        np.testing.assert_allclose(one.homogeneous, M.homogeneous, rtol=0, atol=1e-15)
        np.testing.assert_allclose(batch.homogeneous[k], M.homogeneous, rtol=0, atol=1e-12)
    assert one.se3().isApprox(M, 1e-14)


def test_the_0_3_se3_methods_still_answer_and_say_so(rps):
    m, qs = rps
    P = m.placement(qs[0], "platform")
    with pytest.warns(DeprecationWarning, match=r"placement\(\.\.\.\)\.act .* use placement\(\.\.\.\)\.se3\(\)\.act"):
        x = P.act(np.array([0.1, 0.0, 0.0]))
    np.testing.assert_allclose(x, P.translation + P.rotation @ [0.1, 0.0, 0.0], atol=1e-15)
    with pytest.raises(InputError, match="se3\\(\\) is one pose's"):
        m.placement(qs, "platform").se3()
    with pytest.raises(AttributeError):
        assert P.no_such_thing is None      # never reached


def test_equilibrium_and_its_tangent_of_a_batch_are_the_poses_stacked(rps):
    m, qs = rps
    Ws = W * np.array([[1.0], [0.5], [2.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                       # one spring per member, estimated, may warn
        batch = m.equilibrium(qs, Ws, elements=1, estimate=False)
        one = [m.equilibrium(q, w, elements=1, estimate=False) for q, w in zip(qs, Ws)]
        K = m.tangent_stiffness(qs, W, elements=1, estimate=False)
    assert batch.D.shape == (3, 6) and batch.K_T.shape == (3, 6, 6) and batch.load_factor.shape == (3,)
    for k, e in enumerate(one):
        np.testing.assert_array_equal(batch.D[k], e.D)
        np.testing.assert_array_equal(batch.q[k], e.q)
        assert batch.message[k] == e.message and batch.limit[k] == e.limit and batch.theta[k].keys() == e.theta.keys()
    assert batch.limit_mode is None and batch.error is None
    np.testing.assert_allclose(K[1], m.tangent_stiffness(qs[1], W, elements=1, estimate=False), rtol=0, atol=0)
    with pytest.raises(InputError, match="a batch of 2 loads .* for 3 configurations"):
        m.equilibrium(qs, Ws[:2], elements=1, estimate=False)


def test_modes_mass_matrix_and_limb_wrenches_of_a_batch(rps):
    m, qs = rps
    modes = m.modes(qs, 3, elements=0)
    assert modes.frequencies.shape == (3, 3) and modes.shapes.shape == (3, 3, 6)
    for k, q in enumerate(qs):
        one = m.modes(q, 3, elements=0)
        np.testing.assert_array_equal(modes.frequencies[k], one.frequencies)
        assert modes.columns[k] == one.columns
    M = m.mass_matrix(qs)
    assert M.shape == (3, 6, 6)
    np.testing.assert_array_equal(M[2], m.mass_matrix(qs[2]))
    limbs = m.limb_wrenches(qs)
    assert len(limbs) == 3 and [lw.name for lw in limbs[1]] == [lw.name for lw in m.limb_wrenches(qs[1])]
    K = sum(lw.W @ np.linalg.solve(lw.C, lw.W.T) for lw in limbs[1])           # the screw view's K_M
    np.testing.assert_allclose(K, m.stiffness(qs[1], method="energy"), rtol=1e-9, atol=1e-9 * np.abs(K).max())
    with pytest.raises(InputError, match=r"shape \(1, 3, 9\)"):
        m.mass_matrix(np.zeros((1, 3, 9)))


def test_a_batch_warns_at_the_users_call(rps):
    """A warning a pose raises points where the user called the method, as for one pose (it pointed into the
    loop over the poses), and each message once."""
    m, qs = rps
    W = np.array([2e3, -1e3, -5e3, 2e2, 1e2, 0.0])          # one spring per member is over 0.5 % off here
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        m.equilibrium(qs[[0, 0]], np.stack([W, W]), steps=5, elements=1)         # one pose twice: told once
    told = [w for w in seen if "springs per member" in str(w.message)]
    assert len(told) == 1 and told[0].filename == __file__


def test_the_kinematic_methods_of_a_batch_are_the_poses_stacked(rps):
    """closure_residual, task_values, actuator_values, mobility and closed_loop_jacobian on (N, nq), against each
    pose's call; the task values also against the poses' own placements (scipy's intrinsic angles). They took
    one configuration only (task_values failed inside numpy's broadcasting)."""
    from scipy.spatial.transform import Rotation

    m, qs = rps
    off = qs.copy()
    off[:, 0] += 1e-4                                     # open loops: a residual to compare
    np.testing.assert_allclose(m.closure_residual(off), [m.closure_residual(q) for q in off], rtol=1e-12)
    assert m.closure_residual(qs).shape == (3,) and (m.closure_residual(qs) < 1e-12).all()
    tv = m.task_values(qs)
    P = m.placement(qs, "platform")
    rx, ry, _ = Rotation.from_matrix(P.rotation).as_euler("XYZ").T
    np.testing.assert_allclose(tv["z"], P.translation[:, 2], atol=1e-15)
    np.testing.assert_allclose(np.column_stack([tv["rx"], tv["ry"]]), np.column_stack([rx, ry]), atol=1e-13)
    for k, q in enumerate(qs):
        assert {c: float(v[k]) for c, v in tv.items()} == pytest.approx(m.task_values(q), abs=1e-13)
    A = m.actuator_values(qs)
    assert A.shape == (3, 3)
    np.testing.assert_array_equal(A, [m.actuator_values(q) for q in qs])
    mob = m.mobility(qs)
    assert mob.free.tolist() == [3, 3, 3] and mob.locked.tolist() == [0, 0, 0]
    J = m.closed_loop_jacobian(qs)
    assert J.shape == (3, 6, 3)
    np.testing.assert_array_equal(J, [m.closed_loop_jacobian(q) for q in qs])
