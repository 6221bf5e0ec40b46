"""Closure-keeping motions over a batch (:mod:`pmstiff.core.kinematics.motions`) and the rigid actuator loads
built on them: the compiled Jacobians against the numpy path, the partitioned basis against the SVD's null
space, its fallback, and the loads against virtual work on the SVD's basis (the minimum-norm split where the
machine is redundantly actuated)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pmstiff import gallery
from pmstiff.core.kinematics import compiled_closure, motions
from pmstiff.core.kinematics.batch_assembly import closure_error_batch
from pmstiff.core.machining import path as path_mod

W = np.array([100.0, 50.0, -300.0, 5.0, 3.0, 2.0])
# redundant and overconstrained; six legs; dependent closure rows; parallelograms
MACHINES = ("2upr-2pru", "6-ups", "exechon", "delta")


def _poses(m, n: int = 80) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)
    home = m.task_values(m.home)
    task = {c: v + (0.02 * m.length_scale if c in ("x", "y", "z") else 0.05) * np.sin(2 * np.pi * t + k)
            for k, (c, v) in enumerate(home.items())}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return m.assemble(task=task)


@pytest.fixture(scope="module", params=MACHINES)
def machine(request):
    m = gallery.build(request.param)
    return m, _poses(m)


def _svd_basis(m, qs):
    """The orthonormal null space of the scaled closure Jacobian, pose by pose (numpy's SVD), unscaled."""
    s = m.linkage.v_scale
    out = []
    for Jc in closure_error_batch(m.linkage, qs)[1]:
        sv, Vt = np.linalg.svd(Jc * s)[1:]
        rank = int((sv > 1e-9 * sv.max()).sum())
        out.append(s[:, None] * Vt[rank:].T)
    return np.array(out)


def test_the_compiled_jacobians_are_the_numpy_ones(machine):
    m, qs = machine
    assert len(qs) >= compiled_closure.MIN_POSES and m.linkage.compiled_kinematics is not None
    fid = m.frame_id(m.platform_frame)
    Jc, J = motions.jacobians(m.linkage, qs, fid)
    assert np.abs(Jc - closure_error_batch(m.linkage, qs)[1]).max() <= 1e-12
    assert np.abs(J - m.linkage.frame_batch(qs, (fid,)).J[:, 0]).max() <= 1e-12


def test_the_basis_spans_the_null_space_of_the_closures(machine):
    m, qs = machine
    N = motions.closure_motions(m.linkage, qs)
    V = _svd_basis(m, qs)
    s = m.linkage.v_scale
    assert N.shape == V.shape
    Jc = closure_error_batch(m.linkage, qs)[1]
    assert np.abs(Jc @ N).max() <= 1e-12 * np.abs(N / s[:, None]).max()
    # the same space: V (orthonormal in scaled coordinates) is a combination of N's columns
    Ns, Vs = N / s[:, None], V / s[:, None]
    G = np.linalg.lstsq(Ns[0], Vs[0], rcond=None)[0]
    assert np.abs(Ns[0] @ G - Vs[0]).max() <= 1e-12
    for n_, v_ in zip(Ns, Vs):
        G = np.linalg.lstsq(n_, v_, rcond=None)[0]
        assert np.abs(n_ @ G - v_).max() <= 1e-11


def test_poses_the_partition_does_not_serve_take_the_orthonormal_basis(machine, monkeypatch):
    m, qs = machine
    monkeypatch.setattr(motions, "GROWTH", 0.0)                  # every pose refuses the partitioned basis
    N = motions.closure_motions(m.linkage, qs)
    s = m.linkage.v_scale
    Ns = N / s[:, None]
    assert np.abs(np.swapaxes(Ns, 1, 2) @ Ns - np.eye(N.shape[2])).max() <= 1e-12     # orthonormal
    assert np.abs(closure_error_batch(m.linkage, qs)[1] @ N).max() <= 1e-12


def test_actuator_loads_are_virtual_work_on_every_closure_keeping_motion(machine):
    m, qs = machine
    w = W * (1 + np.arange(len(qs))[:, None] / len(qs))
    tau = path_mod.actuator_loads(m, qs, w)
    V = _svd_basis(m, qs)
    J_o = m.linkage.frame_batch(qs, (m.frame_id(m.platform_frame),)).J[:, 0]
    A = V[:, m.linkage.actuator_v]                                   # actuator rates per motion
    work = np.einsum("nk,nkd->nd", w, J_o @ V)                       # the load's power per motion
    assert np.abs(np.einsum("na,nad->nd", tau, A) - work).max() <= 1e-10 * np.abs(work).max()
    # the minimum-norm split: τ lies in the span of the actuator rates (nothing along a self-stress)
    for t, a in zip(tau, A):
        y = np.linalg.lstsq(a, t, rcond=None)[0]
        assert np.abs(a @ y - t).max() <= 1e-10 * np.abs(t).max()
