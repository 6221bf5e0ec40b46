"""The compiled kinematics (pmstiff.core.kinematics.tree) against Pinocchio's, and the engine on top of it
against the engine on Pinocchio's kinematics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pmstiff import Mechanism, gallery
from pmstiff.core.kinematics import frames, tree
from tests.support.machines import rps3, ups6

W = np.array([20.0, -50.0, -1000.0, 10.0, 5.0, -3.0])


def _random_q(model, rng, n):
    qs = []
    for _ in range(n):
        q = np.empty(model.nq)
        for j in range(1, model.njoints):
            jm = model.joints[j]
            if jm.nq == 4:
                u = rng.normal(size=4)
                q[jm.idx_q:jm.idx_q + 4] = u / np.linalg.norm(u)
            elif jm.nq == 2 and jm.nv == 1:
                a = rng.uniform(-np.pi, np.pi)
                q[jm.idx_q:jm.idx_q + 2] = np.cos(a), np.sin(a)
            else:
                q[jm.idx_q:jm.idx_q + jm.nq] = rng.uniform(-2, 2, jm.nq)
        qs.append(q)
    return np.array(qs)


def _every_joint_type_model():
    """A branching tree with each joint type the compiled path covers, at random placements."""
    pin.seed(3)
    m = pin.Model()
    u = m.addJoint(0, pin.JointModelUniversal(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])),
                   pin.SE3.Random(), "u")
    r = m.addJoint(u, pin.JointModelRevoluteUnaligned(np.array([0.6, 0.0, 0.8])), pin.SE3.Random(), "r")
    s = m.addJoint(r, pin.JointModelSpherical(), pin.SE3.Random(), "s")
    c = m.addJoint(s, pin.JointModelRUBY(), pin.SE3.Random(), "c")
    m.addJoint(c, pin.JointModelPrismaticUnaligned(np.array([0.0, 0.6, 0.8])), pin.SE3.Random(), "p")
    b = m.addJoint(u, pin.JointModelRX(), pin.SE3.Random(), "rx")          # a second branch
    b = m.addJoint(b, pin.JointModelPY(), pin.SE3.Random(), "py")
    m.addJoint(b, pin.JointModelRZ(), pin.SE3.Random(), "rz")
    for j in range(1, m.njoints):
        m.addFrame(pin.Frame(f"f{j}", j, 0, pin.SE3.Random(), pin.FrameType.OP_FRAME))
    return m


def _machines():
    out = [(n, gallery.build(n)) for n in gallery.names()]
    for label, (u, y, _) in (("ups6 S-P-S", ups6(spherical_base=True)), ("rps3", rps3())):
        out.append((label, Mechanism.from_texts(u, y)))
    return out


def _compare(model, lay, qs, fids, jids):
    data = model.createData()
    mask = frames.support_mask(model, fids)
    ref = frames.evaluate(model, data, qs, fids, mask, jids)
    got = frames.evaluate(model, data, qs, fids, mask, jids, layout=lay)
    for name in ("p", "R", "J", "joint_p", "joint_R", "J_world"):
        np.testing.assert_allclose(getattr(got, name), getattr(ref, name), rtol=0, atol=1e-12, err_msg=name)
    # One pose by Pinocchio's own frame Jacobian (LOCAL_WORLD_ALIGNED), not through frames.evaluate.
    pin.computeJointJacobians(model, data, qs[0])
    pin.updateFramePlacements(model, data)
    for k, f in enumerate(fids):
        Jf = pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)
        np.testing.assert_allclose(got.J[0, k], Jf, rtol=0, atol=1e-12)


def test_every_joint_type_equals_pinocchio():
    model = _every_joint_type_model()
    lay = tree.layout(model)
    assert lay is not None and sorted(set(lay.kind[1:].tolist())) == [0, 1, 2, 3, 4]
    rng = np.random.default_rng(0)
    qs = _random_q(model, rng, 20)
    _compare(model, lay, qs, list(range(1, model.nframes)), list(range(1, model.njoints)))
    vs = rng.normal(size=(20, model.nv))
    ref = np.array([pin.integrate(model, q, v) for q, v in zip(qs, vs)])
    np.testing.assert_allclose(tree.integrate(lay, qs, vs), ref, rtol=0, atol=1e-12)
    # the difference, against Pinocchio's, on pairs a moderate step apart and on random pairs (a spherical
    # joint's quaternions of either sign: the shorter rotation)
    q1s = np.array([pin.integrate(model, q, 0.3 * v) for q, v in zip(qs, vs)])
    q1s[::2, model.joints[3].idx_q:model.joints[3].idx_q + 4] *= -1.0
    for a, b in ((qs, q1s), (qs, _random_q(model, rng, 20))):
        ref = np.array([pin.difference(model, q0, q1) for q0, q1 in zip(a, b)])
        np.testing.assert_allclose(tree.difference(lay, a, b), ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tree.difference(lay, qs, qs), 0.0, atol=1e-15)


def test_unaligned_continuous_joint_from_a_urdf():
    urdf = ('<robot name="a"><link name="b"/><link name="c"/><link name="d"/><joint name="j" type="continuous">'
            '<parent link="b"/><child link="c"/><origin xyz="0.1 0.2 0.3" rpy="0.3 0.2 0.1"/>'
            '<axis xyz="0 0.6 0.8"/></joint><joint name="k" type="prismatic"><parent link="c"/><child link="d"/>'
            '<origin xyz="0.4 0 0"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
            '</joint></robot>')
    model = pin.buildModelFromXML(urdf)
    assert model.joints[1].shortname() == "JointModelRevoluteUnboundedUnaligned"
    qs = _random_q(model, np.random.default_rng(2), 6)
    _compare(model, tree.layout(model), qs, list(range(model.nframes)), [1, 2])


def test_uncovered_joint_types_keep_pinocchio():
    m = pin.Model()
    m.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "planar")
    assert tree.layout(m) is None


@pytest.mark.parametrize("label,mech", _machines(), ids=lambda v: v if isinstance(v, str) else "")
def test_machines_kinematics_and_stiffness_equal_the_pinocchio_path(label, mech):
    assert mech.linkage.tree_layout is not None
    rng = np.random.default_rng(1)
    model = mech.model
    _compare(model, mech.linkage.tree_layout, _random_q(model, rng, 5), list(range(model.nframes)), list(range(1, model.njoints)))
    # The engine on the compiled kinematics equals the engine on Pinocchio's, at assembled poses.
    ref = Mechanism(mech.description)
    ref.__dict__["_tree"] = None
    home = mech.task_values(mech.home)
    c = next(iter(mech.task_coordinates))
    task = dict(home, **{c: home[c] + np.linspace(-1, 1, 4) * (0.01 if c in "xyz" else 0.03)})
    Q = mech.assemble(task=task)
    Q_ref = ref.assemble(task=task)
    np.testing.assert_allclose(Q, Q_ref, atol=1e-12)
    # K_M alone (QR null space, stiffness_only) against the full reduction the engine had (energy.reduce).
    K_full = ref._stiffness._reduce(Q_ref, "nan")[1]
    np.testing.assert_allclose(mech.stiffness(Q, method="energy"), K_full, rtol=1e-10,
                               atol=1e-10 * np.abs(K_full).max())
    for method in ("energy", "auto"):
        K, K_ref = mech.stiffness(Q, method=method), ref.stiffness(Q, method=method)
        np.testing.assert_allclose(K, K_ref, rtol=1e-10, atol=1e-10 * np.abs(K_ref).max())
        k, k_ref = mech.stiffness_index(Q, W, method=method), ref.stiffness_index(Q, W, method=method)
        np.testing.assert_allclose(k, k_ref, rtol=1e-10)


@pytest.mark.parametrize("label,mech", _machines(), ids=lambda v: v if isinstance(v, str) else "")
def test_compiled_energy_rows_equal_the_numpy_stacks(label, mech):
    """A_p and A_e of the energy method against frames.frame_jacobians_of and screws.twist_transport."""
    from pmstiff.core.spatial.screws import twist_transport
    sm = mech._stiffness
    rng = np.random.default_rng(4)
    qs = _random_q(mech.model, rng, 4)
    A_p, A_e, _, _ = sm.matrices(qs)
    fb = mech.linkage.frame_batch(qs, sm.frames, True, tuple(sm.joint_ids), frame_jacobians=False)
    F = sm.n_rows
    J = frames.frame_jacobians_of(fb.J_world, fb.p[:, :F], mech.linkage.support_mask(sm.frames)[:F])
    np.testing.assert_allclose(A_p, sm.rows(J[..., sm.p_cols]), rtol=0, atol=1e-13)
    for k, (_, col, _) in enumerate(sm.act_k):
        np.testing.assert_allclose(A_e[:, :, k], sm.rows(J[..., col:col + 1])[..., 0], rtol=0, atol=1e-13)
    for _m, _, kb, c0, mask in sm.member_blocks:
        T = twist_transport(fb.p[:, :F] - fb.p[:, kb, None]) * mask[:F, None, None]
        np.testing.assert_allclose(A_e[:, :, c0:c0 + 6], sm.rows(T), rtol=0, atol=1e-13)


def test_triangular_condition_bound():
    from pmstiff.core.stiffness.energy_rows import triangular_condition
    R = np.triu(np.random.default_rng(0).normal(size=(20, 9, 9))) + 2 * np.eye(9)
    fro = np.linalg.norm(R, axis=(1, 2)) * np.linalg.norm(np.linalg.inv(R), axis=(1, 2))
    got = triangular_condition(R)
    np.testing.assert_allclose(got, fro, rtol=1e-12)
    assert (got >= np.linalg.cond(R)).all()
    R[3, 4, 4] = 0.0
    assert triangular_condition(R)[3] == np.inf
