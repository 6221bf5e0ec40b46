"""Batched assembly (``assemble(task={name: array})``, ``assemble(actuators=(N, n_act))``) against the
single-pose solver and the gallery's closed-form inverse kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import gallery
from pmstiff.errors import ConvergenceError, InputError
from pmstiff.machines import delta, rps


def _grid(m, spans, n):
    home = m.task_values(m.home)
    a, b = list(m.task_coordinates)[:2]
    A, B = np.meshgrid(home[a] + spans[0] * np.linspace(-1, 1, n), home[b] + spans[1] * np.linspace(-1, 1, n),
                       indexing="ij")
    return dict(home, **{a: A.ravel(), b: B.ravel()})


def _span(c):
    return 0.01 if c in "xyz" else 0.05


@pytest.mark.parametrize("name", gallery.names())
def test_batch_equals_single_pose_assembly(name):
    m = gallery.build(name)
    a, b = list(m.task_coordinates)[:2]
    task = _grid(m, (_span(a), _span(b)), 5)
    Q = m.assemble(task=task)
    assert Q.shape == (25, m.model.nq)
    for k in range(0, 25, 4):
        pose = {c: float(np.broadcast_to(v, (25,))[k]) for c, v in task.items()}
        q = m.assemble(task=pose)
        assert q.shape == (m.model.nq,)
        assert m.closure_residual(Q[k]) < 1e-12
        assert m.task_values(Q[k]) == pytest.approx(pose, abs=1e-12)
        np.testing.assert_allclose(Q[k], q, atol=1e-9)       # the same branch as the single-pose solver
    # Actuator batches: the actuator values of those poses give back the same configurations.
    acts = np.array([m.actuator_values(q) for q in Q[::3]])
    Qa = m.assemble(actuators=acts)
    assert Qa.shape == (len(acts), m.model.nq)
    for qa, qt, act in zip(Qa, Q[::3], acts):
        assert m.closure_residual(qa) < 1e-12
        np.testing.assert_allclose(m.actuator_values(qa), act, atol=1e-12)
        np.testing.assert_allclose(qa, qt, atol=1e-8)


def test_delta_grid_keeps_the_elbow_branch():
    """Over a wide grid the motor angles are the knee-out root of the closed-form IK at every pose."""
    m = gallery.build("delta")
    p = gallery.params("delta")
    home = delta.home_task(p)
    X, Y = np.meshgrid(np.linspace(-0.35, 0.35, 15), np.linspace(-0.35, 0.35, 15), indexing="ij")
    Q = m.assemble(task={"x": X.ravel(), "y": Y.ravel(), "z": home["z"]})
    theta = np.array([m.actuator_values(q) for q in Q])
    ik = delta.inverse_kinematics(p, {"x": X.ravel(), "y": Y.ravel(), "z": np.full(X.size, home["z"])})
    np.testing.assert_allclose(theta, ik, atol=1e-9)


def test_3rps_grid_keeps_the_leg_branches():
    """Leg lengths equal the closed-form |b_i s_i| (positive: no leg flips through its R joint)."""
    m = gallery.build("3-rps")
    p = gallery.params("3-rps")
    home = rps.home_task(p)
    RX, RY = np.meshgrid(np.radians(np.linspace(-25, 25, 11)), np.radians(np.linspace(-25, 25, 11)), indexing="ij")
    task = {"z": np.full(RX.size, home["z"]), "rx": RX.ravel(), "ry": RY.ravel()}
    Q = m.assemble(task=task)
    lengths = np.array([m.actuator_values(q) for q in Q])
    np.testing.assert_allclose(lengths, rps.inverse_kinematics(p, task), atol=1e-10)
    r_angles = Q[:, [m.model.joints[m.model.getJointId(f"leg{i}_r")].idx_q for i in (1, 2, 3)]]
    assert (np.abs(np.diff(r_angles.reshape(11, 11, 3), axis=1)) < 0.2).all()


def test_unreachable_poses_nan_or_named():
    m = gallery.build("delta")
    home = delta.home_task(gallery.params("delta"))
    x = np.array([0.0, 0.01, 5.0])                      # 5 m: beyond upper arm + forearm (1.475 m)
    task = {"x": x, "y": 0.0, "z": home["z"]}
    Q = m.assemble(task=task, on_invalid="nan")
    assert np.isfinite(Q[:2]).all() and np.isnan(Q[2]).all()
    with pytest.raises(ConvergenceError, match=r"pose 2 .*'x': 5\.0"):
        m.assemble(task=task)
    assert np.isnan(m.assemble(task={"x": 5.0, "y": 0.0, "z": home["z"]}, on_invalid="nan")).all()
    with pytest.raises(InputError, match="expected \\(N, 3\\)"):
        m.assemble(actuators=np.zeros((4, 2)))
    with pytest.raises(InputError, match="pose 1"):
        m.assemble(task={"x": [0.0, np.nan], "y": 0.0, "z": home["z"]})
    with pytest.raises(InputError, match="on_invalid"):
        m.assemble(task=task, on_invalid="skip")


def test_assemble_grid_is_the_batched_assembly_with_grid_indices():
    from pmstiff.core.kinematics.assembly import assemble_grid
    m = gallery.build("tricept")
    home = m.task_values(m.home)
    a = home["x"] + np.array([-0.02, 0.0, 0.02])
    b = home["y"] + np.array([-0.01, 0.01])
    qs, where = assemble_grid(m.linkage, home, ("x", "y"), a, b)
    assert where == [(i, j) for i in range(3) for j in range(2)]
    for q, (i, j) in zip(qs, where):
        assert m.task_values(q) == pytest.approx(dict(home, x=a[i], y=b[j]), abs=1e-12)


def test_batched_log3_and_jlog3_equal_pinocchio():
    import pinocchio as pin

    from pmstiff.core.kinematics.batch_assembly import jlog3, log3
    rng = np.random.default_rng(5)
    r = rng.normal(size=(12, 3)) * np.array([[1e-6], [1e-3], [0.1], [1.0], [2.0], [3.0]] * 2)
    R = np.array([pin.exp3(v) for v in r])
    got_r = log3(R)
    np.testing.assert_allclose(got_r, [pin.log3(M) for M in R], atol=1e-12)
    # Pinocchio's own Jlog3 switches to a short series near θ = 1e-3 (5e-11 off the closed form there).
    np.testing.assert_allclose(jlog3(R, got_r), [pin.Jlog3(M) for M in R], atol=1e-10)


@pytest.mark.parametrize("order", ["xyz", "xzy", "yxz", "yzx", "zxy", "zyx"])
def test_batched_task_angles_equal_scipy(order):
    from scipy.spatial.transform import Rotation

    from pmstiff.core.kinematics.angles import tait_bryan
    R = Rotation.random(200, random_state=3)
    got = tait_bryan(R.as_matrix(), *["xyz".index(a) for a in order])
    np.testing.assert_allclose(got, R.as_euler(order.upper()), rtol=0, atol=1e-12)


def test_batched_log3_near_a_half_turn_and_at_rest_equals_pinocchio():
    import pinocchio as pin

    from pmstiff.core.kinematics.batch_assembly import log3
    rng = np.random.default_rng(6)
    axes = rng.normal(size=(9, 3))
    axes /= np.linalg.norm(axes, axis=1)[:, None]
    th = np.array([0.0, 1e-9, 9e-5, 1.1e-4, np.pi - 2e-3, np.pi - 9e-4, np.pi - 1e-6, np.pi, 1.5])
    R = np.array([pin.exp3(a * t) for a, t in zip(axes, th)])
    got = log3(R)
    ref = np.array([pin.log3(M) for M in R])
    # at a half-turn r and −r are the same rotation
    same = np.minimum(np.abs(got - ref).max(1), np.abs(got + ref).max(1))
    assert same.max() < 1e-9 and np.abs(got[:4] - ref[:4]).max() < 1e-15


@pytest.mark.parametrize("name", ["2upr-2pru", "exechon"])
def test_a_wider_wave_reach_gives_the_same_configurations_in_fewer_waves(name):
    from pmstiff.core.kinematics.batch_assembly import WAVE_REACH, assemble_batch
    m = gallery.build(name)
    t = np.linspace(0.0, 1.0, 300)
    home = m.task_values(m.home)
    task = {c: v + (0.02 * m.length_scale if c in ("x", "y", "z") else 0.05) * np.sin(2 * np.pi * t + k)
            for k, (c, v) in enumerate(home.items())}
    waves = {}
    qs = {}
    for reach in (WAVE_REACH, 3.0):
        calls = []
        qs[reach] = assemble_batch(m.linkage, None, task, None, "raise", lambda done, n: calls.append(done), reach=reach)
        waves[reach] = len(calls)
    assert np.abs(qs[3.0] - qs[WAVE_REACH]).max() < 1e-12
    assert waves[3.0] < waves[WAVE_REACH] / 2


def test_a_spherical_jointed_path_starts_each_pose_from_the_secant_on_the_joints_groups(monkeypatch):
    """A 6-UPS written with spherical joints (quaternions: nq ≠ nv) along a straight path: a pose that continues
    its source's step starts from q_s ⊕ Σ_j c_j·(q_j ⊖ q_s) over the poses before it on the line, Pinocchio's
    integrate and difference, so its start is a guess of order h² to h⁴ (much nearer its solution than its
    source is); the compiled extrapolation agrees with Pinocchio's."""
    import pinocchio as pin

    from pmstiff import Mechanism
    from pmstiff.core.kinematics import batch_assembly, compiled_closure, compiled_newton
    from tests.support.machines import ups6

    u, y, _ = ups6(spherical_base=True)
    m = Mechanism.from_texts(u, y)
    assert m.model.nq > m.model.nv
    home = m.task_values(m.home)
    n = 80
    task = dict(home, x=home["x"] + np.linspace(0.0, 0.04, n), rz=home["rz"] + np.linspace(0.0, 0.2, n))
    waves = []
    real = batch_assembly.continuation

    def continuation(X, start, x0, weights, solve_wave, *a):
        def recorded(idx, Q0):
            waves.append((idx.copy(), Q0.copy()))
            return solve_wave(idx, Q0)
        return real(X, start, x0, weights, recorded, *a)

    monkeypatch.setattr(batch_assembly, "continuation", continuation)
    Q = m.assemble(task=task)
    monkeypatch.undo()
    model = m.model
    idx = np.concatenate([w[0] for w in waves[2:]])
    Q0 = np.vstack([w[1] for w in waves[2:]])
    assert len(idx) > n // 2
    guess = np.array([np.abs(pin.difference(model, a, b)).max() for a, b in zip(Q0, Q[idx])])
    step = np.abs(pin.difference(model, Q[0], Q[1])).max()
    assert np.median(guess) < 0.05 * step
    # the kernel's secant against Pinocchio's group operations
    rng = np.random.default_rng(1)
    Qs, Qc, c = Q[3:43], np.stack([Q[2:42], Q[1:41], Q[:40]], axis=1), rng.uniform(-3.0, 3.0, (40, 3))
    c[::2, 1:] = 0.0                                   # the secant alone: c = (−α, 0, 0)
    ref = np.array([pin.integrate(model, qs, sum(cj * pin.difference(model, qs, qj) for cj, qj in zip(cs, qc)))
                    for qs, qc, cs in zip(Qs, Qc, c)])
    np.testing.assert_allclose(compiled_newton.secant(m.linkage.compiled_kinematics, Qs, Qc, c), ref, atol=1e-12)
    assert compiled_closure.for_batch(m.linkage, n) is not None
