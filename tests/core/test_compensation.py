"""Compliance compensation (docs/path.md 3): a closed form (a rigid platform on six actuator springs), the
commands' consistency with the closures, and its errors. Against the FE as the plant: tests/fea/test_compensation.py."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pmstiff import gallery
from pmstiff.errors import ConvergenceError, InputError, UnreachablePoseError
from tests.core.test_nonlinear import _platform_pose, _spring_ups

K = 2.0e6
W = np.array([2.0e4, -1.5e4, -6.0e4, 3.0e3, -2.0e3, 4.0e3])


def _leg_commands(geo, k, x_nom, w) -> np.ndarray:
    """Rest lengths of six springs that hold a rigid platform at the pose ``x_nom`` (translation, rotation
    vector from home) under ``w`` at o: the platform's balance is linear in the spring forces there."""
    B, P, o = geo["B"], geo["P"], geo["o"]
    p, R = o + x_nom[:3], Rotation.from_rotvec(x_nom[3:]).as_matrix()
    S = p + (P - o) @ R.T
    d = S - B
    L = np.linalg.norm(d, axis=1)
    A = np.vstack([d.T, np.cross(S - p, d).T])                  # F_i = s_i·d_i on the platform
    s = np.linalg.solve(A, -w)
    return L + s * L / k                                        # s_i = −k·(L_i − u_i)/L_i


def test_six_springs_closed_form():
    m, geo = _spring_ups(K)
    x1 = np.array([0.01, -0.012, 0.02, 0.03, -0.02, 0.04])
    R1 = Rotation.from_rotvec(x1[3:]).as_euler("XYZ")            # the task's rx, ry, rz (rotation_order xyz)
    path = {"x": [0.0, x1[0]], "y": [0.0, x1[1]], "z": [geo["o"][2], geo["o"][2] + x1[2]],
            "rx": [0.0, R1[0]], "ry": [0.0, R1[1]], "rz": [0.0, R1[2]]}
    c = m.compensate(path, W, nonlinear=True, tol=1e-13)
    assert c.model == "nonlinear" and c.controlled == ("x", "y", "z", "rx", "ry", "rz") and c.uncorrectable.shape == (2, 0)
    for i, x in enumerate([np.zeros(6), x1]):
        u = _leg_commands(geo, K, x, W)
        L = np.linalg.norm(geo["o"] + x[:3] + (geo["P"] - geo["o"]) @ Rotation.from_rotvec(x[3:]).as_matrix().T
                           - geo["B"], axis=1)
        assert np.abs(c.actuators[i] - u).max() <= 1e-9 * np.abs(u - L).max()
    # the uncompensated error was real, and equals the independent model's
    assert np.abs(c.before[0, :3] - _platform_pose(geo, K, W)[:3]).max() <= 1e-9 * np.abs(c.before[0, :3]).max()
    assert np.abs(c.before[0, :3]).max() > 1e-3


def test_a_path_written_past_90_deg_is_compensated_and_answered_in_its_angles():
    """The six-spring closed form at a pose written (rx + π, π − ry, rz + π): the same rest lengths, and the
    commands in the path's own angles (they came back as the other triple and ry unwrapped to 420°, in 29
    steps, each warning that the library's own values were degrees)."""
    import warnings

    from pmstiff import PmStiffWarning
    m, geo = _spring_ups(K)
    x1 = np.array([0.01, -0.012, 0.02, 0.03, -0.02, 0.04])
    a, b, g = Rotation.from_rotvec(x1[3:]).as_euler("XYZ")
    path = {"x": [x1[0]], "y": [x1[1]], "z": [geo["o"][2] + x1[2]], "rx": [a + np.pi], "ry": [np.pi - b],
            "rz": [g + np.pi]}
    with warnings.catch_warnings():
        warnings.simplefilter("error", PmStiffWarning)
        c = m.compensate(path, W, nonlinear=True, tol=1e-13)
    plain = m.compensate(dict(path, rx=[a], ry=[b], rz=[g]), W, nonlinear=True, tol=1e-13)
    assert c.iterations == plain.iterations
    u = _leg_commands(geo, K, x1, W)
    L = np.linalg.norm(geo["o"] + x1[:3] + (geo["P"] - geo["o"]) @ Rotation.from_rotvec(x1[3:]).as_matrix().T
                       - geo["B"], axis=1)
    assert np.abs(c.actuators[0] - u).max() <= 1e-9 * np.abs(u - L).max()
    for k in ("rx", "ry", "rz"):
        assert abs(c.task[k][0] - path[k][0]) < 0.1                           # its own triple, not π or 2π off


def test_commands_are_consistent_with_every_closure():
    m = gallery.build("2upr-2pru")                                   # redundantly actuated: 4 actuators, 3 DoF
    t = np.linspace(0, 1, 6)
    path = {"z": 0.6 + 0.02 * t, "ry": 0.05 * np.sin(3 * t), "rx": 0.05 * np.cos(3 * t)}
    w = np.array([400.0, -300.0, -2000.0, 20.0, -30.0, 10.0])
    c = m.compensate(path, w)
    assert np.abs(c.residual).max() <= 1e-9
    for i in range(6):
        assert m.closure_residual(c.q[i]) < 1e-12
        assert np.allclose(c.actuators[i], m.actuator_values(c.q[i]), rtol=0, atol=1e-15)
        tv = m.task_values(c.q[i])
        assert max(abs(tv[k] - c.task[k][i]) for k in path) < 1e-10
    # the commands moved, by about the deflection, and left the parasitic part (x, y, rz) in place
    assert np.abs(c.task["z"] - path["z"]).max() > 1e-7
    assert c.uncontrolled == ("x", "y", "rz")
    lin = m.path_error(path, w, at="o")
    assert np.abs(c.before[:, :3] - lin.translation).max() <= 1e-6 * np.abs(lin.translation).max()


def test_compensation_errors():
    m = gallery.build("3-rps")
    path = {"z": [0.65, 0.66], "rx": [0.0, 0.02], "ry": [0.0, 0.0]}
    with pytest.raises(ConvergenceError, match="compensation of path point 0 did not converge in 1 steps"):
        m.compensate(path, [3000.0, 0, -5000, 0, 0, 0], tol=1e-18, max_iter=1)
    with pytest.raises(InputError, match="tol = -1"):
        m.compensate(path, [3000.0, 0, -5000, 0, 0, 0], tol=-1)
    with pytest.raises(InputError, match=r"2 wrenches \(shape \(2, 6\)\) for 3 configurations"):
        m.compensate({k: v + [v[-1]] for k, v in path.items()}, np.zeros((2, 6)))
    upr = gallery.build("2upr-2pru")
    with pytest.raises(UnreachablePoseError, match="path point 1 of 2"):
        upr.compensate({"z": [0.6, 0.6], "ry": [0.0, 1.5], "rx": [0.0, 0.0]}, np.zeros(6))


def test_a_3rps_puts_its_tool_back_on_z_and_keeps_its_parasitic_error():
    """Through path_error at the commanded path (another code path): the loaded tool lands on the nominal
    tool's z, and its x, y are off by the uncorrectable part the compensation reports."""
    g = gallery.build("3-rps")
    from pmstiff import Mechanism
    m = Mechanism.from_texts(g.description.urdf_text, g.description.yaml_text + "tool: {offset: [0.03, 0.0, -0.12]}\n")
    t = np.linspace(0, 1, 8)
    path = {"z": 0.62 + 0.04 * t, "rx": 0.08 * np.sin(2 * np.pi * t), "ry": 0.08 * np.cos(2 * np.pi * t)}
    w = np.array([1500.0, -1000.0, -6000.0, 40.0, 60.0, 30.0])
    c = m.compensate(path, w, tol=1e-12)
    nominal = m.path_error(path, np.zeros(6)).position
    loaded = m.path_error(c.task, w)
    landed = loaded.position + loaded.translation
    scale = np.abs(loaded.translation).max()
    assert np.abs(landed[:, 2] - nominal[:, 2]).max() <= 1e-9 * scale
    assert np.abs((landed - nominal)[:, :2] - c.uncorrectable[:, :2]).max() <= 1e-9 * scale
    assert np.abs(c.uncorrectable[:, :2]).max() > 0.3 * np.abs(c.before[:, :2]).max()     # not corrected
    assert np.allclose(c.actuator_forces, loaded.actuator_forces, rtol=1e-9, atol=0)


def test_a_numpy_tolerance_is_a_number():
    m = gallery.build("3-rps")
    path = {"z": [0.65, 0.66], "rx": [0.0, 0.02], "ry": [0.0, 0.0]}
    w = [3000.0, 0, -5000, 0, 0, 0]
    a, b = m.compensate(path, w, tol=np.float32(1e-6)), m.compensate(path, w, tol=float(np.float32(1e-6)))
    assert type(a.tol) is float and a.tol == b.tol
    assert np.array_equal(a.actuators, b.actuators) and np.abs(a.residual).max() <= a.tol
