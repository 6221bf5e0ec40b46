"""A 3-RRR spherical wrist (tests/support/agile_eye.py) against its closed-form inverse kinematics: poses far
from home keep home's working mode, a middle angle past ±90° is the rotation it names, and the gimbal lock
of the task's angles is said."""

from __future__ import annotations

import numpy as np
import pytest

from pmstiff import Mechanism
from pmstiff.errors import InputError
from tests.support import agile_eye as ae


@pytest.fixture(scope="module")
def eye():
    return Mechanism.from_texts(*ae.texts())


def _check(m, q, t, mode=True):
    """The platform at rotation(t) and (``mode``) the actuators at the closed form's (home working mode)."""
    R = ae.rotation(*t)
    np.testing.assert_allclose(m.placement(q, "o").rotation, R, atol=1e-12)
    if not mode:
        return
    off = np.angle(np.exp(1j * (np.asarray(m.actuator_values(q)) - ae.actuators(R))))
    np.testing.assert_allclose(off, 0.0, atol=1e-9)


@pytest.mark.parametrize("t", [(1.597, 0.414, -0.85), (-1.553, 1.178, -1.325), (0.421, 1.183, 1.356),
                               (-0.588, -0.015, -1.439)])
def test_a_single_pose_far_from_home_stays_on_homes_working_mode(eye, t):
    """Gauss–Newton straight from home to these poses lands a limb on its other working mode (the actuator
    half a turn off the closed form's): a pose so far is reached in steps along the line from home."""
    _check(eye, eye.assemble(task=dict(zip(("rx", "ry", "rz"), t))), t)


@pytest.mark.parametrize("t", [(0.0, 1.75, 0.0), (0.4, 2.0, -0.3), (-0.2, -1.9, 0.5)])
def test_a_middle_angle_past_90_deg_is_the_rotation_it_names(eye, t):
    """The task's angles are read with ry within ±90°, (rx + π, π − ry, rz + π) being the same rotation: a target
    past 90° was out of the residual's reach (a limb said not to reach it). (At ry = ±90° limb 1's axes line
    up, a singularity of the limb that the way from home crosses: its working mode past it is either.)"""
    _check(eye, eye.assemble(task=dict(zip(("rx", "ry", "rz"), t))), t, mode=False)


@pytest.mark.parametrize("n", [7, 70])                 # the numpy path and the compiled pass
def test_a_batch_across_90_deg_assembles(eye, n):
    """(ry within 1.3-1.9 rad: no NaN row, each the rotation it names.)"""
    ry = np.linspace(1.3, 1.9, n)
    Q = eye.assemble(task={"rx": 0.1, "ry": ry, "rz": -0.2})
    for k in range(0, n, max(1, n // 7)):
        _check(eye, Q[k], (0.1, ry[k], -0.2), mode=False)


def test_the_gimbal_lock_of_the_task_angles_is_said(eye):
    with pytest.raises(InputError, match=r"ry = \+90 deg is at the gimbal lock of the task's xyz angles"):
        eye.assemble(task={"rx": 0.3, "ry": np.pi / 2, "rz": 0.2})
    ry = np.array([0.2, np.pi / 2, 0.25])
    Q = eye.assemble(task={"rx": 0.3, "ry": ry, "rz": 0.2}, on_invalid="nan")
    assert np.isnan(Q).any(1).tolist() == [False, True, False]
    with pytest.raises(InputError, match=r"task pose 1 = .*gimbal lock"):
        eye.assemble(task={"rx": 0.3, "ry": ry, "rz": 0.2})


def test_a_batch_far_from_home_stays_on_homes_working_mode(eye):
    """A batch whose nearest pose is far from home: that pose is reached in steps first (a first wave straight
    from home landed limbs on their other working mode), the others from it."""
    for centre in [(1.597, 0.414, -0.85), (0.421, 1.183, 1.356)]:
        t = np.linspace(0.0, 1.0, 70)[:, None] * np.array([0.1, 0.05, 0.08]) + np.array(centre)
        Q = eye.assemble(task={"rx": t[:, 0], "ry": t[:, 1], "rz": t[:, 2]})
        for k in range(0, 70, 10):
            _check(eye, Q[k], t[k])


@pytest.mark.parametrize("order", ["xyz", "xzy", "yxz", "yzx", "zxy", "zyx"])
def test_the_canonical_angles_are_the_same_rotation(order):
    """(a + π, π − b, c + π) for a middle angle past ±90°, against scipy's rotation of the angles as given."""
    from scipy.spatial.transform import Rotation

    from pmstiff.core.kinematics.angles import canonical
    rng = np.random.default_rng(4)
    X = rng.uniform(-4.0, 4.0, (200, 3))
    names = ["r" + a for a in order]
    Y = canonical(names, X, order)
    assert (np.abs(Y[:, 1]) <= np.pi / 2).all() and (np.abs(X[:, 1]) > np.pi / 2).sum() > 50
    np.testing.assert_allclose(Rotation.from_euler(order.upper(), Y).as_matrix(),
                               Rotation.from_euler(order.upper(), X).as_matrix(), atol=1e-12)


def test_forward_kinematics_takes_a_motor_angle_by_any_turn(eye):
    """The same motor angles written in [0, 2π) (an encoder's 0..360°): the steps from home went almost a full
    turn the long way round, through singularities, and landed on another branch (the platform 1.3 off)."""
    t = (0.3, 0.2, -0.4)
    A = ae.actuators(ae.rotation(*t))
    turned = np.where(A < 0, A + 2 * np.pi, A)
    assert (turned != A).any()
    _check(eye, eye.assemble(actuators=turned), t, mode=False)
    for q in eye.assemble(actuators=np.tile(turned, (70, 1))):
        _check(eye, q, t, mode=False)
