"""A 6-RSS rotary hexapod (tests/support/hexa_rss.py, rods free to spin about their lines) against its closed-form
inverse kinematics: a scattered batch of crank angles is assembled on the branch the angles came from."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import Mechanism, PmStiffWarning
from tests.support import hexa_rss as hx

TASK = ("x", "y", "z", "rx", "ry", "rz")


@pytest.fixture(scope="module")
def hexa():
    m = Mechanism.from_texts(*hx.texts())
    rng = np.random.default_rng(5)
    poses = np.column_stack([rng.uniform(-0.09, 0.09, 80), rng.uniform(-0.09, 0.09, 80),
                             hx.Z0 + rng.uniform(-0.03, 0.03, 80), rng.uniform(-0.2, 0.2, (80, 3))])
    poses = np.array([p for p in poses if hx.actuators(p) is not None])
    return m, poses, np.array([hx.actuators(p) for p in poses])


def test_the_task_batch_has_the_closed_forms_crank_angles(hexa):
    m, poses, A = hexa
    Q = m.assemble(task=dict(zip(TASK, poses.T)))
    np.testing.assert_allclose(m.actuator_values(Q), A, atol=1e-12)


@pytest.mark.parametrize("tiles", [1, 2])              # 38 poses: numpy; 76: the compiled pass
def test_a_scattered_batch_of_crank_angles_keeps_their_branch(hexa, tiles):
    """The poses are up to 1.35 rad of crank travel apart: a pose solved straight from its nearest solved one
    landed on another assembly branch (rows 9 and 17, loops closed, nothing said); one that far is solved
    alone, in steps from it."""
    m, poses, A = hexa
    Q = m.assemble(actuators=np.tile(A, (tiles, 1)))
    values = m.task_values(Q)
    got = np.column_stack([values[c] for c in TASK])
    np.testing.assert_allclose(got, np.tile(poses, (tiles, 1)), atol=1e-10)


def test_compensation_of_a_machine_with_idle_motions(hexa):
    """The rods' spins are motions the loops leave that move neither the task frame nor the tool: the commands'
    Jacobian is taken over the motions that move them (it refused: "12 degrees of freedom and 6 task
    coordinates"). The compensated commands put the loaded platform back on the path."""
    m = hexa[0]
    path = {"x": np.array([0.0, 0.01]), "y": 0.0, "z": hx.Z0, "rx": 0.0, "ry": 0.0, "rz": np.array([0.0, 0.05])}
    w = np.array([60.0, -40.0, -150.0, 0.5, -0.3, 2.0])
    comp = m.compensate(path, w)
    nominal = np.column_stack([np.array([0.0, 0.01]), np.zeros(2), np.full(2, hx.Z0)])
    D = m.deformation(comp.q, w)                                      # the platform's, at o
    values = m.task_values(comp.q)
    loaded = np.column_stack([values[c] for c in ("x", "y", "z")]) + D[:, :3]
    assert np.abs(D[:, :3]).max() > 1e-6                             # the load moves it
    np.testing.assert_allclose(loaded, nominal, atol=1e-9)


def test_the_loaded_equilibrium_with_idle_motions_is_that_of_the_machine_without_them(hexa):
    """The rods' spins have no stiffness and no load works on them: the equilibrium's Newton steps along them
    were anything (numpy's eigh failed, or 40× the time, with scipy's singular-matrix warnings). The same
    hexapod with universal joints across the rods (no spin) is the independent answer."""
    import warnings

    from scipy.linalg import LinAlgWarning
    m = hexa[0]
    u = Mechanism.from_texts(*hx.texts(ujoint=True))
    assert u.mobility(u.home).free == 6
    w = 20.0 * np.array([60.0, -40.0, -150.0, 0.5, -0.3, 2.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", LinAlgWarning)
        spun = m.equilibrium(m.home, w, elements=2)
    held = u.equilibrium(u.home, w, elements=2)
    lin = u.deformation(u.home, w)
    assert np.abs(held.D - lin).max() > 1e-3 * np.abs(lin).max()           # the nonlinear answer differs
    np.testing.assert_allclose(spun.D, held.D, atol=1e-9 * np.abs(held.D).max())


def test_the_screw_view_asked_for_says_when_the_energy_method_answers(hexa):
    """A rod free to spin makes its limb's passive twists dependent: method="limbs" gave the energy method's K_M
    without a word (docs/format.md: "limbs" forces the screw view)."""
    m = hexa[0]
    with pytest.warns(PmStiffWarning, match=r'method="limbs": the screw view does not take 1 of 1 poses'):
        K = m.stiffness(m.home, method="limbs")
    np.testing.assert_allclose(K, m.stiffness(m.home, method="energy"), rtol=0, atol=1e-9 * np.abs(K).max())
