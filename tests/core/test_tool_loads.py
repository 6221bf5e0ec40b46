"""Results at the tool beyond the linear stiffness (docs/loads.md 8): the nonlinear equilibrium and K_T with the
wrench at the tool point of the deformed platform, against a rigid platform on six springs solved here, against
finite differences of the equilibrium at the tool, and at zero load against the carrying of the results at o;
the modes' shapes and the reflected inertia at the tool against the twist carrying. The corotational FE with the
load at the tool: tests/fe/test_tool_fe.py."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import root
from scipy.spatial.transform import Rotation

from pmstiff import Mechanism, gallery
from pmstiff.core.loads.nonlinear import Statics
from pmstiff.core.spatial.screws import shift_twist, shift_wrench, twist_shift_matrix
from pmstiff.errors import InputError
from tests.core.test_nonlinear import _spring_ups

OFFSET = np.array([0.06, -0.04, -0.2])               # the tool in the platform frame (m)
K = 2.0e6
W = np.array([2.0e4, -1.5e4, -6.0e4, 3.0e3, -2.0e3, 4.0e3])


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def with_tool(m) -> Mechanism:
    return Mechanism.from_texts(m.description.urdf_text, m.description.yaml_text + f"tool: {{offset: {OFFSET.tolist()}}}\n")


@pytest.fixture(scope="module")
def springs():
    base, geo = _spring_ups(K)
    return with_tool(base), geo


def _rigid_platform(m, geo, q, w, moving: bool, offset=OFFSET, steps: int = 10) -> np.ndarray:
    """The tool's displacement (translation, rotation vector) of a rigid platform on six springs of rest length the
    legs at ``q``, a dead force ``w[:3]`` at the tool point (``offset`` in the platform frame) and a couple ``w[3:]``: the force's arm turns with the
    platform (``moving``) or stays the unloaded one (the wrench carried to o before loading). Solved here, with
    scipy's root finder in load steps, independently of the engine."""
    M0 = m.placement(q, "platform")
    p0, R0 = np.array(M0.translation), np.array(M0.rotation)
    P_loc = geo["P"] - geo["o"]                        # the S centres in the platform frame (home: R = I)
    B = geo["B"]
    L0 = np.linalg.norm(p0 + P_loc @ R0.T - B, axis=1)

    def residual(x, s):
        R = Rotation.from_rotvec(x[3:]).as_matrix() @ R0
        p = p0 + x[:3]
        S = p + P_loc @ R.T
        d = S - B
        L = np.linalg.norm(d, axis=1)
        F = -(K * (L - L0))[:, None] * d / L[:, None]
        arm = R @ offset if moving else R0 @ offset
        return np.concatenate([F.sum(0) + s * w[:3], np.cross(S - p, F).sum(0) + s * (w[3:] + np.cross(arm, w[:3]))])

    x = np.zeros(6)
    for s in np.linspace(0, 1, steps + 1)[1:]:
        x = root(residual, x, args=(s,), method="lm", options={"xtol": 1e-15, "ftol": 1e-15}).x
    assert np.abs(residual(x, 1.0)).max() < 1e-9 * np.abs(w).max()
    R = Rotation.from_rotvec(x[3:]).as_matrix() @ R0
    return np.r_[x[:3] + (R - R0) @ offset, x[3:]]


def test_the_equilibrium_with_the_wrench_at_the_tool_is_a_rigid_platform_whose_arm_turns(springs):
    m, geo = springs
    q = m.assemble(task={"x": 0.01, "y": -0.01, "z": 0.82, "rx": 0.05, "ry": 0.02, "rz": -0.03})
    eq = m.equilibrium(q, W, at="tool")
    assert eq.at == "tool" and eq.load_factor == 1.0 and not eq.limit
    turning = _rigid_platform(m, geo, q, W, moving=True)
    assert _rel(eq.D, turning) < 1e-9
    # the wrench carried to o at the unloaded pose is the other model: the arm that does not turn
    r = m.placement(q, "platform").rotation @ OFFSET
    eq_o = m.equilibrium(q, shift_wrench(W, -r))
    fixed = _rigid_platform(m, geo, q, W, moving=False)
    D_o = np.r_[eq_o.D[:3] + (Rotation.from_rotvec(eq_o.D[3:]).as_matrix() - np.eye(3)) @ r, eq_o.D[3:]]
    assert _rel(D_o, fixed) < 1e-9
    assert _rel(turning, fixed) > 1e-3                                  # the turning arm matters at this load
    # at a thousandth of the load the two agree to about a thousandth of that difference (it goes as the load²)
    small = m.equilibrium(q, 1e-3 * W, at="tool").D
    small_o = m.equilibrium(q, shift_wrench(1e-3 * W, -r)).D
    small_o = np.r_[small_o[:3] + (Rotation.from_rotvec(small_o[3:]).as_matrix() - np.eye(3)) @ r, small_o[3:]]
    assert _rel(small, small_o) < 3e-3 * _rel(turning, fixed)
    # and the linear answer at the tool is the first order of both
    assert _rel(1e3 * small, m.deformation(q, W, at="tool")) < 1e-3


def test_the_tangent_at_the_tool_is_the_derivative_of_the_equilibrium_there():
    """A machine with members (its K_C real), one spring per member throughout (the derivative holds for each)."""
    m = with_tool(gallery.build("3-rps"))
    q, w = m.home, np.array([3000.0, -2000.0, -1.0e4, 300.0, 200.0, 100.0])
    one = {"elements": 1, "estimate": False}
    K_T = m.tangent_stiffness(q, w, at="tool", **one)
    C_fd = np.zeros((6, 6))
    for i in range(6):
        e = np.zeros(6)
        e[i] = 10.0 if i < 3 else 1.0
        C_fd[:, i] = (m.equilibrium(q, w + e, at="tool", steps=1, **one).D
                      - m.equilibrium(q, w - e, at="tool", steps=1, **one).D) / (2 * e[i])
    assert _rel(np.linalg.inv(K_T), C_fd) < 1e-6
    # it is not K_T at o under the carried wrench, carried to the tool: the arm turns under the load
    r = m.placement(q, "platform").rotation @ OFFSET
    K_o = m.tangent_stiffness(q, shift_wrench(w, -r), **one)
    Ti = twist_shift_matrix(-r)
    assert _rel(K_T, Ti.T @ K_o @ Ti) > 1e-4


def test_at_zero_load_the_results_at_the_tool_are_those_at_o_carried():
    m = with_tool(gallery.build("3-rps"))
    q = m.home
    r = m.placement(q, "platform").rotation @ OFFSET
    Ti = twist_shift_matrix(-r)
    one = {"elements": 1, "estimate": False}
    eq_t, eq_o = m.equilibrium(q, np.zeros(6), at="tool", **one), m.equilibrium(q, np.zeros(6), **one)
    assert np.abs(eq_t.D).max() < 1e-15
    assert _rel(eq_t.K_T, Ti.T @ eq_o.K_T @ Ti) < 1e-12
    assert _rel(eq_t.K_T, m.stiffness(q, at="tool")) < 1e-9             # the linear K_M at the tool
    # the first-order self-weight deflection at the tool, of the augmented tree, is the one at o carried
    g, w = np.array([0.0, 0.0, -9.81]), np.array([300.0, -200.0, -1000.0, 5.0, 6.0, 7.0])
    D_t = Statics(m, q, g, 1, "tool").linear_deformation(w)
    D_o = Statics(m, q, g, 1).linear_deformation(shift_wrench(w, -r))
    assert _rel(D_t, shift_twist(D_o, r)) < 1e-12
    assert _rel(m.deformation(q, w, gravity=g, at="tool"), D_t) < 1e-9
    # a machine without a tool key: the tool is o
    plain = gallery.build("3-rps")
    assert np.array_equal(plain.equilibrium(q, w, at="tool", **one).D, plain.equilibrium(q, w, **one).D)
    with pytest.raises(InputError, match="at = 'tip'"):
        m.equilibrium(q, w, at="tip")
    with pytest.raises(InputError, match="at = 'tip'"):
        m.tangent_stiffness(q, w, at="tip")


def test_modes_and_inertia_at_the_tool_are_the_twists_carried():
    m = with_tool(gallery.build("3-rps"))
    q = m.home
    r = m.placement(q, "platform").rotation @ OFFSET
    modes_o, modes_t = m.modes(q, 3), m.modes(q, 3, at="tool")
    assert modes_t.at == "tool" and modes_o.at == "o"
    assert np.array_equal(modes_t.frequencies, modes_o.frequencies)
    assert _rel(modes_t.shapes, np.array([np.r_[s[:3] + np.cross(s[3:], r), s[3:]] for s in modes_o.shapes])) < 1e-14
    M_o, M_t = m.mass_matrix(q), m.mass_matrix(q, at="tool")
    # the kinetic energy of each mode's platform motion is the same at both points
    for s_o, s_t in zip(modes_o.shapes, modes_t.shapes):
        assert abs(s_t @ M_t @ s_t - s_o @ M_o @ s_o) < 1e-12 * (s_o @ M_o @ s_o)
    Ti = twist_shift_matrix(-r)
    assert _rel(M_t, Ti.T @ M_o @ Ti) < 1e-14
    with pytest.raises(InputError, match="at = 'TOOL'"):
        m.modes(q, 3, at="TOOL")


def test_a_start_from_a_nearby_solution_gives_the_load_stepped_equilibrium(springs):
    """Statics.equilibrium(start=): Newton at the full load from a neighbour's solution (what path_error and
    compensate do along a path); a start that does not fit or that Newton leaves far behind goes back to the steps."""
    m, _ = springs
    q0 = m.assemble(task={"x": 0.0, "y": 0.0, "z": 0.8, "rx": 0.0, "ry": 0.0, "rz": 0.0})
    q1 = m.assemble(task={"x": 0.003, "y": -0.002, "z": 0.805, "rx": 0.01, "ry": 0.0, "rz": -0.01})
    near = Statics(m, q0, None, 1, "tool").equilibrium(W)
    st = Statics(m, q1, None, 1, "tool")
    stepped = st.equilibrium(W)
    started = st.equilibrium(W, start=near.state)
    assert started.message.startswith("full load reached (Newton from a nearby solution)")
    assert stepped.message == "full load reached"
    assert _rel(started.D, stepped.D) < 1e-10 and _rel(started.K_T, stepped.K_T) < 1e-8
    # a start of another tree, or one Newton moves by more than half its own deflection: the load steps
    dv, lam = near.state
    assert st.equilibrium(W, start=(dv[:-1], lam)).message == "full load reached"
    assert st.equilibrium(W, start=(-dv, lam)).message == "full load reached"
