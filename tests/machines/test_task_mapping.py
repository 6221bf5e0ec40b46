"""The one (z, β, γ) ↔ task mapping against the closed-form assembly, and the engine's forward kinematics
(``Manipulator.forward_kinematics`` = ``Mechanism.assemble``) against the constraint-model solver of
tests/support/constraint_fk.py."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import Design, InputError, Manipulator
from pmstiff.machines import paper_2upr_2pru
from pmstiff.machines.upr_pru.kinematics import random_reachable_poses
from pmstiff.machines.upr_pru.task import TASK, pose_of, task_of
from tests.support import constraint_fk

TABLE1, PROTOTYPE = Design(), Design.prototype()


@pytest.fixture(scope="module", params=[TABLE1, PROTOTYPE], ids=["table1", "prototype"])
def manip(request):
    return Manipulator(request.param)


def test_task_of_names_the_sidecar_coordinates(manip):
    assert TASK == ("z", "ry", "rx") == manip.mechanism.task_coordinates == paper_2upr_2pru.TASK
    assert task_of(0.6, 0.1, -0.2) == {"z": 0.6, "ry": 0.1, "rx": -0.2}
    assert all(isinstance(v, float) for v in task_of(0.6, 0.1, -0.2).values())


def test_round_trip_scalar_and_batch():
    z, b, g = random_reachable_poses(TABLE1, 7, seed=4)
    back = pose_of(task_of(z, b, g))
    for a, c in zip(back, (z, b, g)):
        assert a.shape == (7,)
        np.testing.assert_array_equal(a, c)
    assert pose_of(task_of(0.61, -0.3, 0.25)) == (0.61, -0.3, 0.25)
    zz, bb, gg = pose_of(task_of(0.6, np.array([0.1, 0.2]), 0.0))     # broadcast
    assert zz.shape == bb.shape == gg.shape == (2,) and zz.tolist() == [0.6, 0.6]


@pytest.mark.parametrize("bad", [{"z": 0.6, "ry": 0.1}, {"z": 0.6, "ry": 0.1, "rx": 0.0, "rz": 0.0},
                                 {"z": 0.6, "ry": "a", "rx": 0.0}, {"z": np.nan, "ry": 0.1, "rx": 0.0}, (0.6, 0.1, 0.0)])
def test_pose_of_rejects_bad_task(bad):
    with pytest.raises(InputError):
        pose_of(bad)


@pytest.mark.parametrize("pose", [(0.0, 0.1, 0.1), (0.6, np.pi / 2, 0.0), ("z", 0.0, 0.0)])
def test_task_of_rejects_bad_pose(pose):
    with pytest.raises(InputError, match="pose"):
        task_of(*pose)


def test_engine_assembly_at_task_of_is_the_closed_form(manip):
    """``Mechanism.assemble(task=task_of(...))`` lands on the closed-form configuration (paper Eqs. 1–4)."""
    mech = manip.mechanism
    z, b, g = random_reachable_poses(manip.design, 12, seed=5)
    closed = manip.configuration(z, b, g)
    for n in range(len(z)):
        q = mech.assemble(task=task_of(z[n], b[n], g[n]), q0=manip.home)
        np.testing.assert_allclose(q, closed[n], rtol=0, atol=1e-12)
        back = pose_of(mech.task_values(q))
        np.testing.assert_allclose(back, (z[n], b[n], g[n]), rtol=0, atol=1e-12)
    Q = mech.assemble(task=task_of(z[:4], b[:4], g[:4]), q0=manip.home)              # batch
    np.testing.assert_allclose(Q, closed[:4], rtol=0, atol=1e-12)


def test_forward_kinematics_equals_the_constraint_model_solver(manip):
    z, b, g = random_reachable_poses(manip.design, 10, seed=3)
    qa = manip.inverse_kinematics(z, b, g)
    ours = np.stack(manip.forward_kinematics(qa), axis=-1)
    theirs = np.array([constraint_fk.forward_kinematics(manip, v) for v in qa])
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ours, np.stack([z, b, g], -1), rtol=0, atol=1e-12)


def test_constraint_models_close_at_the_engine_assembly(manip):
    """The independent closure models see the engine's configuration as closed."""
    q = manip.mechanism.assemble(task=task_of(float(np.mean(manip.design.z_range)), 0.15, -0.1))
    err, jac = constraint_fk.closure_error(manip, q)
    assert err.shape == (18,) and jac.shape == (18, 16)
    assert np.abs(err).max() < 1e-12
